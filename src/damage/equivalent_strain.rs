//! Equivalent strains.

use crate::tensor::SymTensor2;
use serde::{Deserialize, Serialize};

/// Which scalar measure of a full strain drives damage, chosen apart from
/// the softening curve (`Kurumatani::with_equivalent_strain`,
/// `Oliver::with_equivalent_strain`). Each gives `σ/E` under uniaxial
/// tension `σ`, so that damage starts at `f_t` there.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum EquivalentStrain {
    /// [`modified_von_mises`] with `k = f_c / f_t` (the default): tension
    /// and, `k` times less, compression.
    #[default]
    ModifiedVonMises,
    /// Rankine: the largest principal strain, its positive part
    /// (`ε_zz` one of the three).
    Rankine,
    /// Mazars: `sqrt(Σ_k ⟨ε_k⟩₊²)` over the three principal strains.
    Mazars,
}

impl EquivalentStrain {
    /// The name the examples and `summary.json` use.
    pub fn name(self) -> &'static str {
        match self {
            Self::ModifiedVonMises => "modified-von-mises",
            Self::Rankine => "rankine",
            Self::Mazars => "mazars",
        }
    }

    /// The Rankine or Mazars strain of a full strain (dimensionless);
    /// `None` for the modified von Mises strain, which needs the
    /// material's constants ([`modified_von_mises`]).
    #[inline]
    pub fn principal_measure(self, strain: &SymTensor2) -> Option<f64> {
        let [e1, e2, e3] = strain.principal_values_3d();
        let pos = |v: f64| v.max(0.0);
        match self {
            Self::ModifiedVonMises => None,
            Self::Rankine => Some(pos(e1)),
            Self::Mazars => Some((pos(e1).powi(2) + pos(e2).powi(2) + pos(e3).powi(2)).sqrt()),
        }
    }
}

/// Modified von Mises equivalent strain (de Vree et al. 1995) of a full
/// strain tensor, for strength ratio `k = f_c / f_t` and Poisson's ratio
/// `nu`:
///
/// `ε_eq = (k-1)/(2k(1-2ν)) I1 + 1/(2k) sqrt(((k-1)/(1-2ν))² I1² + 12k/(1+ν)² J2)`
///
/// with `I1 = tr ε`, `J2 = ½ e:e`. Uniaxial tension `σ` gives `σ/E`,
/// uniaxial compression `σ/(kE)`.
#[inline]
pub fn modified_von_mises(strain: &SymTensor2, k: f64, nu: f64) -> f64 {
    let i1 = strain.trace();
    let j2 = strain.j2();
    let a = (k - 1.0) / (1.0 - 2.0 * nu);
    (a * i1 + (a * a * i1 * i1 + 12.0 * k / ((1.0 + nu) * (1.0 + nu)) * j2).sqrt()) / (2.0 * k)
}

/// Whether the modified von Mises equivalent strain of `strain` exceeds
/// `kappa`, for compressive and tensile strengths `f_c`, `f_t` (Pa, so that
/// `k = f_c / f_t`) and Poisson's ratio `nu`: the same inequality as
/// `modified_von_mises(strain, f_c / f_t, nu) > kappa`, multiplied through by
/// positive constants and squared, so that it takes neither a division nor
/// a square root. It can differ from that comparison only where the two
/// sides agree to rounding.
#[inline]
pub fn modified_von_mises_exceeds(
    strain: &SymTensor2,
    f_c: f64,
    f_t: f64,
    nu: f64,
    kappa: f64,
) -> bool {
    // ε_eq > κ  ⇔  A + sqrt(A² + 2 f_c f_t (1-2ν)² · 6 J2) > 2 f_c κ (1-2ν)(1+ν)
    // with A = (1+ν)(f_c - f_t) I1 (multiplying by f_t (1-2ν)(1+ν) > 0).
    let (e, one_m2nu, one_pnu) = (strain, 1.0 - 2.0 * nu, 1.0 + nu);
    let a = one_pnu * (f_c - f_t) * e.trace();
    let six_j2 = (e.xx - e.yy) * (e.xx - e.yy)
        + (e.yy - e.zz) * (e.yy - e.zz)
        + (e.zz - e.xx) * (e.zz - e.xx)
        + 6.0 * e.xy * e.xy;
    let r = 2.0 * f_c * kappa * one_m2nu * one_pnu - a;
    r < 0.0 || a * a + 2.0 * f_c * f_t * one_m2nu * one_m2nu * six_j2 > r * r
}

/// [`modified_von_mises_exceeds`] for four full strains at once, given
/// component by component (`[xx, yy, xy, zz]`), with four histories
/// `kappa`: the same operations, term for term, in branch-free loops over
/// the four.
#[inline(always)]
pub fn modified_von_mises_exceeds_x4(
    strain: [[f64; 4]; 4],
    f_c: f64,
    f_t: f64,
    nu: f64,
    kappa: [f64; 4],
) -> [bool; 4] {
    let [xx, yy, xy, zz] = strain;
    let (one_m2nu, one_pnu) = (1.0 - 2.0 * nu, 1.0 + nu);
    // The factors, as the single test rounds them (left to right).
    let (ca, cr, cj) = (
        one_pnu * (f_c - f_t),
        2.0 * f_c,
        2.0 * f_c * f_t * one_m2nu * one_m2nu,
    );
    // Each quantity in a loop of its own over the four, which the
    // compiler keeps in vector registers.
    let a: [f64; 4] = std::array::from_fn(|l| ca * (xx[l] + yy[l] + zz[l]));
    let six_j2: [f64; 4] = std::array::from_fn(|l| {
        (xx[l] - yy[l]) * (xx[l] - yy[l])
            + (yy[l] - zz[l]) * (yy[l] - zz[l])
            + (zz[l] - xx[l]) * (zz[l] - xx[l])
            + 6.0 * xy[l] * xy[l]
    });
    let r: [f64; 4] = std::array::from_fn(|l| cr * kappa[l] * one_m2nu * one_pnu - a[l]);
    let lhs: [f64; 4] = std::array::from_fn(|l| a[l] * a[l] + cj * six_j2[l]);
    std::array::from_fn(|l| (r[l] < 0.0) | (lhs[l] > r[l] * r[l]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exceeds_agrees_with_the_equivalent_strain() {
        let (fc, ft, nu) = (31.9e6, 3.19e6, 0.2);
        let k = fc / ft;
        // Strains of every kind: tension, compression, shear, mixed, with
        // the out-of-plane component of plane strain.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for n in 0..20_000 {
            let s = SymTensor2::new(3e-4 * next(), 3e-4 * next(), 2e-4 * next(), 1e-4 * next());
            let eq = modified_von_mises(&s, k, nu);
            let kappas = [1e-4, 0.5 * eq.abs(), 0.999 * eq, 1.001 * eq, 2.0 * eq.abs()];
            for kappa in kappas {
                assert_eq!(
                    modified_von_mises_exceeds(&s, fc, ft, nu, kappa),
                    eq > kappa,
                    "{s:?} eq {eq} kappa {kappa}"
                );
            }
            // Four at once: each lane answers as the single test, with the
            // strain in a different lane each time.
            let lane = n % 4;
            let mut strain = [[0.0; 4]; 4];
            for (c, v) in [s.xx, s.yy, s.xy, s.zz].into_iter().enumerate() {
                strain[c] = [v * 0.5, -v, v * 1.5, v];
                strain[c][lane] = v;
            }
            let kappa = [kappas[0], kappas[2], kappas[3], kappas[4]];
            let four = modified_von_mises_exceeds_x4(strain, fc, ft, nu, kappa);
            for l in 0..4 {
                let e = SymTensor2::new(strain[0][l], strain[1][l], strain[2][l], strain[3][l]);
                assert_eq!(
                    four[l],
                    modified_von_mises_exceeds(&e, fc, ft, nu, kappa[l])
                );
            }
        }
    }

    fn uniaxial_stress_strain(sigma: f64, e: f64, nu: f64) -> SymTensor2 {
        SymTensor2::new(sigma / e, -nu * sigma / e, 0.0, -nu * sigma / e)
    }

    #[test]
    fn uniaxial_tension_and_compression() {
        let (e, nu, k) = (31.03e9, 0.2, 10.0);
        let t = modified_von_mises(&uniaxial_stress_strain(3.0e6, e, nu), k, nu);
        assert!(
            (t - 3.0e6 / e).abs() < 1e-12 * t.abs().max(1e-30) + 1e-18,
            "{t}"
        );
        let c = modified_von_mises(&uniaxial_stress_strain(-3.0e6, e, nu), k, nu);
        assert!((c - 3.0e6 / (k * e)).abs() < 1e-18, "{c}");
        // Rotating the axes does not change it.
        let s = SymTensor2::from_principal(3.0e6 / e, -nu * 3.0e6 / e, 0.7, -nu * 3.0e6 / e);
        assert!((modified_von_mises(&s, k, nu) - t).abs() < 1e-18);
    }

    #[test]
    fn rankine_and_mazars_give_the_uniaxial_stress_strain_and_ignore_compression() {
        let (e, nu) = (31.03e9, 0.2);
        let t = uniaxial_stress_strain(3.19e6, e, nu);
        for m in [EquivalentStrain::Rankine, EquivalentStrain::Mazars] {
            let v = m.principal_measure(&t).unwrap();
            assert!((v - 3.19e6 / e).abs() < 1e-15, "{m:?}: {v}");
            let c = uniaxial_stress_strain(-3.19e6, e, nu);
            // Compression along x stretches y and z by ν σ / E.
            let v = m.principal_measure(&c).unwrap();
            let lateral = nu * 3.19e6 / e;
            let want = match m {
                EquivalentStrain::Rankine => lateral,
                _ => lateral * 2f64.sqrt(),
            };
            assert!((v - want).abs() < 1e-15, "{m:?}: {v} vs {want}");
        }
        // Equibiaxial in-plane tension with ε_zz = 0: Rankine sees one
        // principal strain, Mazars both.
        let b = SymTensor2::new(1e-4, 1e-4, 0.0, 0.0);
        assert_eq!(EquivalentStrain::Rankine.principal_measure(&b), Some(1e-4));
        let m = EquivalentStrain::Mazars.principal_measure(&b).unwrap();
        assert!((m - 1e-4 * 2f64.sqrt()).abs() < 1e-18);
        let all = SymTensor2::new(-1e-4, -2e-4, 0.0, -1e-5);
        assert_eq!(EquivalentStrain::Mazars.principal_measure(&all), Some(0.0));
        assert_eq!(
            EquivalentStrain::ModifiedVonMises.principal_measure(&b),
            None
        );
    }

    #[test]
    fn a_law_answers_its_measure_one_and_four_at_a_time_alike() {
        use crate::damage::{DamageLaw, FractureMaterial, Kurumatani};
        let m = FractureMaterial::koyna_concrete();
        let k0 = m.threshold();
        let mut seed = 3u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 8.0 * k0
        };
        for measure in [
            EquivalentStrain::ModifiedVonMises,
            EquivalentStrain::Rankine,
            EquivalentStrain::Mazars,
        ] {
            let law = Kurumatani::new(m).unwrap().with_equivalent_strain(measure);
            for _ in 0..200 {
                let e: [[f64; 4]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
                let four = law.exceeds_x4(e, [k0; 4]);
                for l in 0..4 {
                    let t = SymTensor2::new(e[0][l], e[1][l], e[2][l], e[3][l]);
                    assert_eq!(four[l], law.exceeds(&t, k0), "{measure:?}");
                    let by_value = law.equivalent_strain(&t) > k0;
                    if (law.equivalent_strain(&t) - k0).abs() > 1e-12 * k0 {
                        assert_eq!(four[l], by_value, "{measure:?}");
                    }
                }
            }
        }
    }
}
