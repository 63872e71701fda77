//! How a particle's damage degrades its stress: in every direction, only
//! in tension (a spectral split of the strain), all but volumetric
//! compression (a volumetric–deviatoric split), or that with the damaged
//! part sliding as frictional rubble.

use crate::material::Constitutive;
use crate::tensor::SymTensor2;
use serde::{Deserialize, Serialize};

/// How damage `D` degrades the stress of the strain `ε` (the out-of-plane
/// strain `ε_zz` set by the material's plane condition; `λ`, `μ` the
/// material's Lamé constants from its bulk and shear moduli).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum StressSplit {
    /// `σ = (1 - D) C : ε`: compression is degraded as much as tension.
    /// The total-Lagrangian default. The updated-Lagrangian formulation
    /// does not degrade its stress with this choice: the bond factors carry
    /// the damage into every pair sum.
    #[default]
    Isotropic,
    /// `σ = λ [(1 - D) ⟨tr ε⟩₊ + ⟨tr ε⟩₋] I + 2μ [(1 - D) ε₊ + ε₋]`, with
    /// `ε₊`, `ε₋` the parts of `ε` with its positive and negative
    /// principal strains (`ε_zz` one of them): a damaged particle carries
    /// compression as if intact, tension `(1 - D)` of it. Damage is driven
    /// by the tensile energy `ψ⁺` only, and the stiffness-proportional
    /// damping stress is this split of the strain rate.
    Spectral,
    /// `σ = K [(1 - D) ⟨tr ε⟩₊ + ⟨tr ε⟩₋] I + 2μ (1 - D) e`, with `K` the
    /// bulk modulus and `e = ε - ⅓ tr ε I` the deviator (`ε_zz`
    /// included; Amor, Marigo & Maurini 2009): a damaged particle keeps
    /// only volumetric compression, so a crack band pushed shut carries
    /// its compression (at the bulk modulus) but no shear, opened or
    /// not. Damage is driven by `ψ⁺ = K/2 ⟨tr ε⟩₊² + μ e : e`, and the
    /// damping stress is this split of the strain rate.
    VolumetricDeviatoric,
    /// [`Self::VolumetricDeviatoric`] plus the damaged part's shear as
    /// cohesionless frictional rubble: `σ = σ_vd + D s_r`, with the
    /// rubble's deviatoric stress `s_r = 2μ (e - e_p)` held to
    /// `‖s_r‖ ≤ √2 friction p` by a radial return that moves its slip
    /// strain `e_p` (deviatoric, a history of each particle), and
    /// `p = -K ⟨tr ε⟩₋ ≥ 0` (Pa) the pressure the split keeps. In simple
    /// shear under a pressure `p` a fully damaged particle carries up to
    /// `friction × p` and slides beyond it, dissipating `D s_r : Δe_p`
    /// (J/m³); in tension it carries nothing, as the
    /// volumetric–deviatoric split. Damage is driven as there, and the
    /// damping stress is that split of the strain rate. Total-Lagrangian
    /// only (the slip is measured from the reference configuration).
    Frictional {
        /// Friction coefficient of the rubble in simple shear (1), finite
        /// and non-negative; 0 is the volumetric–deviatoric split.
        friction: f64,
    },
}

impl StressSplit {
    /// The name the examples and `summary.json` use (`isotropic`,
    /// `spectral`, `volumetric-deviatoric`, `frictional`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Isotropic => "isotropic",
            Self::Spectral => "spectral",
            Self::VolumetricDeviatoric => "volumetric-deviatoric",
            Self::Frictional { .. } => "frictional",
        }
    }

    /// The rubble's friction coefficient (1): that of
    /// [`Self::Frictional`], none for the other splits.
    pub fn friction(self) -> Option<f64> {
        match self {
            Self::Frictional { friction } => Some(friction),
            _ => None,
        }
    }

    /// Checks the split's parameters: a friction coefficient finite and
    /// non-negative.
    pub fn validate(self) -> crate::error::Result<()> {
        match self.friction() {
            Some(f) if !(f.is_finite() && f >= 0.0) => Err(crate::error::Error::invalid(
                "friction",
                f,
                "must be finite and non-negative",
            )),
            _ => Ok(()),
        }
    }

    /// Whether the split degrades a damaged particle's stress by parts
    /// (every split but [`Self::Isotropic`]).
    pub fn by_parts(self) -> bool {
        self != Self::Isotropic
    }

    /// The degraded Cauchy stress (Pa), in-plane components and `zz`, of
    /// the in-plane small strain `strain` (its `zz` is ignored and set by
    /// the plane condition) at damage `d` ∈ [0, 1]. Isotropic:
    /// `(1 - d)` times [`Constitutive::stress`]; the other splits,
    /// undamaged: [`Constitutive::stress`] itself (the split's value,
    /// which they round differently). [`Self::Frictional`]: the
    /// volumetric–deviatoric stress, without the rubble's shear (which
    /// needs the slip: [`Self::sliding_stress`]).
    pub fn stress<C: Constitutive>(self, material: &C, strain: &SymTensor2, d: f64) -> SymTensor2 {
        match self {
            Self::Isotropic => material.stress(strain) * (1.0 - d),
            Self::Spectral if d == 0.0 => material.stress(strain),
            Self::Spectral => {
                let (lambda, mu) = lame(material);
                let parts = Parts::of(&material.full_strain(strain));
                let keep = 1.0 - d;
                let a = lambda * (keep * parts.tr.max(0.0) + parts.tr.min(0.0));
                let (p, n) = (&parts.pos, &parts.neg);
                let m = 2.0 * mu;
                SymTensor2::new(
                    a + m * (keep * p.xx + n.xx),
                    a + m * (keep * p.yy + n.yy),
                    m * (keep * p.xy + n.xy),
                    a + m * (keep * p.zz + n.zz),
                )
            }
            Self::VolumetricDeviatoric | Self::Frictional { .. } if d == 0.0 => {
                material.stress(strain)
            }
            Self::VolumetricDeviatoric | Self::Frictional { .. } => {
                let m = 2.0 * material.shear_modulus() * (1.0 - d);
                let e = material.full_strain(strain);
                let (tr, dev) = (e.trace(), e.deviatoric());
                let vol = material.bulk_modulus() * ((1.0 - d) * tr.max(0.0) + tr.min(0.0));
                SymTensor2::new(
                    vol + m * dev.xx,
                    vol + m * dev.yy,
                    m * dev.xy,
                    vol + m * dev.zz,
                )
            }
        }
    }

    /// The degraded stress (Pa) of [`Self::stress`] with the rubble's shear
    /// of [`Self::Frictional`] added for the slip strain `slip`
    /// (deviatoric, `zz = -(xx + yy)`), which the radial return updates;
    /// returns the stress and the energy density (J/m³) the slip
    /// dissipated, `D s_r : Δe_p ≥ 0`. The other splits: [`Self::stress`],
    /// the slip untouched, nothing dissipated. Undamaged (`d = 0`) the
    /// slip is not moved.
    pub fn sliding_stress<C: Constitutive>(
        self,
        material: &C,
        strain: &SymTensor2,
        d: f64,
        slip: &mut SymTensor2,
    ) -> (SymTensor2, f64) {
        let base = self.stress(material, strain, d);
        let friction = match self {
            Self::Frictional { friction } if d != 0.0 => friction,
            _ => return (base, 0.0),
        };
        let g2 = 2.0 * material.shear_modulus();
        let e = material.full_strain(strain);
        let trial = (e.deviatoric() - *slip) * g2;
        let pressure = -material.bulk_modulus() * e.trace().min(0.0);
        let cap = std::f64::consts::SQRT_2 * friction * pressure;
        let norm = trial.double_dot(&trial).sqrt();
        if norm <= cap {
            return (base + trial * d, 0.0);
        }
        // Radial return onto the cap; the slip takes up the rest, which
        // keeps it deviatoric (the trial stress is).
        let rubble = if norm > 0.0 {
            trial * (cap / norm)
        } else {
            trial
        };
        let step = (trial - rubble) * (1.0 / g2);
        *slip += step;
        (base + rubble * d, d * rubble.double_dot(&step))
    }

    /// The tensile and compressive parts `(ψ⁺, ψ⁻)` (J/m³) of the strain
    /// energy density of `strain` (in-plane; `zz` from the plane
    /// condition): `ψ± = λ/2 ⟨tr ε⟩±² + μ ε± : ε±`. They sum to
    /// [`Constitutive::energy_density`] for a linear isotropic material.
    pub fn energy_parts<C: Constitutive>(material: &C, strain: &SymTensor2) -> (f64, f64) {
        let (lambda, mu) = lame(material);
        let parts = Parts::of(&material.full_strain(strain));
        let sq = |e: &SymTensor2| e.double_dot(e);
        (
            0.5 * lambda * parts.tr.max(0.0).powi(2) + mu * sq(&parts.pos),
            0.5 * lambda * parts.tr.min(0.0).powi(2) + mu * sq(&parts.neg),
        )
    }

    /// The energy density (J/m³) that damage dissipates as it grows: the
    /// whole [`Constitutive::energy_density`] (isotropic), its tensile
    /// part `ψ⁺` (spectral) or all but its volumetric compression
    /// (volumetric–deviatoric).
    pub fn driving_energy<C: Constitutive>(self, material: &C, strain: &SymTensor2) -> f64 {
        match self {
            Self::Isotropic => material.energy_density(strain),
            Self::Spectral => Self::energy_parts(material, strain).0,
            Self::VolumetricDeviatoric | Self::Frictional { .. } => {
                let e = material.full_strain(strain);
                let (tr, dev) = (e.trace(), e.deviatoric());
                0.5 * material.bulk_modulus() * tr.max(0.0).powi(2)
                    + material.shear_modulus() * dev.double_dot(&dev)
            }
        }
    }
}

/// The Lamé constants `(λ, μ)` (Pa) of a material from its bulk and shear
/// moduli.
fn lame<C: Constitutive>(material: &C) -> (f64, f64) {
    let mu = material.shear_modulus();
    (material.bulk_modulus() - 2.0 * mu / 3.0, mu)
}

/// A strain's trace and its positive and negative parts.
struct Parts {
    tr: f64,
    pos: SymTensor2,
    neg: SymTensor2,
}

impl Parts {
    /// The split of the full strain `e`: in plane through the projector on
    /// the larger principal direction, `zz` by its sign.
    fn of(e: &SymTensor2) -> Self {
        let centre = 0.5 * (e.xx + e.yy);
        let radius = (0.5 * (e.xx - e.yy)).hypot(e.xy);
        let (e1, e2) = (centre + radius, centre - radius);
        let pos = |v: f64| v.max(0.0);
        // ε₊ = s (ε - e2 I) + ⟨e2⟩₊ I with s = (⟨e1⟩₊ - ⟨e2⟩₊) / (e1 - e2),
        // the divided difference (its limit where e1 = e2).
        let s = if e1 > e2 {
            (pos(e1) - pos(e2)) / (e1 - e2)
        } else if e1 > 0.0 {
            1.0
        } else {
            0.0
        };
        let plus = SymTensor2::new(
            s * (e.xx - e2) + pos(e2),
            s * (e.yy - e2) + pos(e2),
            s * e.xy,
            pos(e.zz),
        );
        Self {
            tr: e.xx + e.yy + e.zz,
            pos: plus,
            neg: *e - plus,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{ElasticMaterial, LinearElastic};
    use approx::assert_relative_eq;

    fn concrete() -> ElasticMaterial {
        ElasticMaterial {
            young_modulus: 31.027e9,
            poisson_ratio: 0.2,
            density: 2643.0,
        }
    }

    fn models() -> [LinearElastic; 2] {
        [
            LinearElastic::plane_strain(concrete()).unwrap(),
            LinearElastic::plane_stress(concrete()).unwrap(),
        ]
    }

    fn close(a: &SymTensor2, b: &SymTensor2, scale: f64) {
        for (x, y) in [(a.xx, b.xx), (a.yy, b.yy), (a.xy, b.xy), (a.zz, b.zz)] {
            assert_relative_eq!(x, y, epsilon = 1e-12 * scale);
        }
    }

    /// Strains with every sign pattern of the principal values, rotated.
    fn strains() -> Vec<SymTensor2> {
        let mut out = Vec::new();
        for (e1, e2) in [
            (1e-4, 5e-5),
            (1e-4, -3e-4),
            (-1e-4, -2e-4),
            (2e-4, 2e-4),
            (0.0, 0.0),
        ] {
            for t in [0.0, 0.3, 1.1, 2.0] {
                let (c, s) = (f64::cos(t), f64::sin(t));
                out.push(SymTensor2::new(
                    e1 * c * c + e2 * s * s,
                    e1 * s * s + e2 * c * c,
                    (e1 - e2) * c * s,
                    0.0,
                ));
            }
        }
        out
    }

    #[test]
    fn undamaged_the_split_is_the_material_stress() {
        for m in models() {
            for e in strains() {
                let s = StressSplit::Spectral.stress(&m, &e, 0.0);
                close(&s, &m.stress(&e), 1e7);
                let iso = StressSplit::Isotropic.stress(&m, &e, 0.3);
                close(&iso, &(m.stress(&e) * 0.7), 1e7);
            }
        }
    }

    #[test]
    fn a_fully_damaged_particle_carries_uniaxial_compression_and_no_tension() {
        let m = LinearElastic::plane_strain(concrete()).unwrap();
        // Uniaxial strain along x (plane strain: ε_yy = ε_zz = 0).
        let c = SymTensor2::new(-1e-4, 0.0, 0.0, 0.0);
        let s = StressSplit::Spectral.stress(&m, &c, 1.0);
        close(&s, &m.stress(&c), 1e7);
        let t = SymTensor2::new(1e-4, 0.0, 0.0, 0.0);
        for d in [0.0, 0.4, 1.0] {
            let s = StressSplit::Spectral.stress(&m, &t, d);
            close(&s, &(m.stress(&t) * (1.0 - d)), 1e7);
        }
        // Isotropic degradation takes the compression too.
        assert_eq!(StressSplit::Isotropic.stress(&m, &c, 1.0).xx, 0.0);
    }

    #[test]
    fn mixed_strain_keeps_the_compressive_principal_stress() {
        // Tension along x, compression along y, rotated by 30°: a fully
        // damaged particle keeps the compressive part, `λ ⟨tr⟩₋ + 2μ e2`
        // along y' (here tr < 0).
        let m = LinearElastic::plane_strain(concrete()).unwrap();
        let (lambda, mu) = lame(&m);
        let (e1, e2, t) = (1e-4, -3e-4, 30f64.to_radians());
        let (c, s) = (t.cos(), t.sin());
        let e = SymTensor2::new(
            e1 * c * c + e2 * s * s,
            e1 * s * s + e2 * c * c,
            (e1 - e2) * c * s,
            0.0,
        );
        let sigma = StressSplit::Spectral.stress(&m, &e, 1.0);
        let p = sigma.principal();
        let tr = e1 + e2;
        assert_relative_eq!(p.min, lambda * tr + 2.0 * mu * e2, max_relative = 1e-12);
        assert_relative_eq!(p.max, lambda * tr, max_relative = 1e-12);
        assert_relative_eq!(sigma.zz, lambda * tr, max_relative = 1e-12);
    }

    #[test]
    fn the_volumetric_deviatoric_split_keeps_only_volumetric_compression() {
        for m in models() {
            let vd = StressSplit::VolumetricDeviatoric;
            for e in strains() {
                // Undamaged it is the material's stress; its driving
                // energy and the kept volumetric compression's energy sum
                // to the strain energy.
                close(&vd.stress(&m, &e, 0.0), &m.stress(&e), 1e7);
                let full = m.full_strain(&e);
                let tr = full.xx + full.yy + full.zz;
                let kept = 0.5 * m.bulk_modulus() * tr.min(0.0).powi(2);
                let sum = vd.driving_energy(&m, &e) + kept;
                assert_relative_eq!(sum, m.energy_density(&e), epsilon = 1e-9);
                // Fully damaged: a pressure `K ⟨tr ε⟩₋`, no shear.
                let s = vd.stress(&m, &e, 1.0);
                let p = m.bulk_modulus() * tr.min(0.0);
                close(&s, &SymTensor2::new(p, p, 0.0, p), 1e7);
            }
        }
        // Shear alone: degraded by 1 - D whatever its sign (the spectral
        // split keeps its compressive principal part).
        let m = models()[0];
        let shear = SymTensor2::new(0.0, 0.0, 1e-4, 0.0);
        let s = StressSplit::VolumetricDeviatoric.stress(&m, &shear, 0.9);
        assert_relative_eq!(s.xy, 0.1 * m.stress(&shear).xy, max_relative = 1e-12);
        assert!(StressSplit::Spectral.stress(&m, &shear, 0.9).xy > 0.5 * m.stress(&shear).xy);
        assert_eq!(
            StressSplit::VolumetricDeviatoric.name(),
            "volumetric-deviatoric"
        );
    }

    /// The pressure `p = -K ⟨tr ε⟩₋` and the deviatoric stress `s` of a
    /// stress `sigma`.
    fn pressure_and_deviator(sigma: &SymTensor2) -> (f64, SymTensor2) {
        (-sigma.trace() / 3.0, sigma.deviatoric())
    }

    #[test]
    fn fully_damaged_rubble_holds_shear_to_its_friction_and_slides_beyond() {
        let m = models()[0];
        let friction = 0.7;
        let split = StressSplit::Frictional { friction };
        // Compression, most across y, then simple shear growing past the
        // cap.
        let mut slip = SymTensor2::ZERO;
        let (mut held, mut slid) = (false, false);
        for k in 0..=40 {
            let gamma = 2e-5 * k as f64;
            let e = SymTensor2::new(-6e-5, -1e-4, 0.5 * gamma, 0.0);
            let before = slip;
            let (sigma, w) = split.sliding_stress(&m, &e, 1.0, &mut slip);
            let (p, dev) = pressure_and_deviator(&sigma);
            // A fully damaged particle's pressure is the split's.
            let tr = m.full_strain(&e).trace();
            assert_relative_eq!(p, -m.bulk_modulus() * tr, max_relative = 1e-12);
            let (norm, cap) = (dev.double_dot(&dev).sqrt(), 2f64.sqrt() * friction * p);
            assert!(norm <= cap * (1.0 + 1e-12), "{norm} > {cap} at γ = {gamma}");
            if slip == before {
                held = true;
                assert_eq!(w, 0.0);
            } else {
                // Sliding: on the cap, dissipating, the slip deviatoric.
                slid = true;
                assert_relative_eq!(norm, cap, max_relative = 1e-12);
                assert!(w > 0.0);
                assert!(slip.trace().abs() < 1e-12 * slip.double_dot(&slip).sqrt());
            }
        }
        assert!(held && slid);
        // In tension it carries nothing but the residual (none at D = 1),
        // and with no friction it is the volumetric–deviatoric split.
        let t = SymTensor2::new(1e-4, 2e-5, 3e-5, 0.0);
        let (sigma, _) = split.sliding_stress(&m, &t, 1.0, &mut SymTensor2::default());
        close(&sigma, &SymTensor2::ZERO, 1e7);
        let none = StressSplit::Frictional { friction: 0.0 };
        let vd = StressSplit::VolumetricDeviatoric;
        for e in strains() {
            for d in [0.0, 0.3, 1.0] {
                let (sigma, _) = none.sliding_stress(&m, &e, d, &mut SymTensor2::default());
                close(&sigma, &vd.stress(&m, &e, d), 1e7);
                // Undamaged it is the material, and the slip stays put.
                let mut slip = SymTensor2::new(1e-5, -1e-5, 0.0, 0.0);
                let (sigma, w) = split.sliding_stress(&m, &e, 0.0, &mut slip);
                if d == 0.0 {
                    close(&sigma, &m.stress(&e), 1e7);
                    assert_eq!((w, slip.xx), (0.0, 1e-5));
                }
            }
        }
        assert_eq!(split.name(), "frictional");
        assert!(split.validate().is_ok());
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            assert!(StressSplit::Frictional { friction: bad }
                .validate()
                .is_err());
        }
    }

    #[test]
    fn a_shear_cycle_under_compression_dissipates_the_work_the_rubble_takes() {
        // Damage 0.8 under fixed compression, then the shear strain swings
        // to ±2e-4 and back to zero: the work `∮ σ : dε` is the energy the
        // slip reports dissipated plus the change of the rubble's stored
        // energy `D s_r : s_r / 4μ` (the rest of the stress derives from a
        // potential and gives back what it takes over a closed path).
        for m in models() {
            let (d, split) = (0.8, StressSplit::Frictional { friction: 0.7 });
            let g2 = 2.0 * m.shear_modulus();
            let strain = |gamma: f64| SymTensor2::new(-2e-5, -1e-4, 0.5 * gamma, 0.0);
            let stored = |e: &SymTensor2, slip: &SymTensor2| {
                let r = (m.full_strain(e).deviatoric() - *slip) * g2;
                d * r.double_dot(&r) / (2.0 * g2)
            };
            let mut slip = SymTensor2::ZERO;
            let (mut sigma, _) = split.sliding_stress(&m, &strain(0.0), d, &mut slip);
            let start = stored(&strain(0.0), &slip);
            let steps = 20_000;
            let gamma = |k: usize| 2e-4 * (k as f64 / steps as f64 * std::f64::consts::TAU).sin();
            let (mut work, mut dissipated) = (0.0, 0.0);
            for k in 1..=steps {
                let (e0, e1) = (strain(gamma(k - 1)), strain(gamma(k)));
                let (next, w) = split.sliding_stress(&m, &e1, d, &mut slip);
                let de = m.full_strain(&e1) - m.full_strain(&e0);
                work += 0.5 * (sigma + next).double_dot(&de);
                dissipated += w;
                sigma = next;
            }
            let end = stored(&strain(0.0), &slip);
            assert!(dissipated > 0.0);
            assert_relative_eq!(work, dissipated + end - start, max_relative = 1e-3);
        }
    }

    #[test]
    fn the_energy_parts_sum_to_the_strain_energy() {
        for m in models() {
            for e in strains() {
                let (plus, minus) = StressSplit::energy_parts(&m, &e);
                assert!(plus >= 0.0 && minus >= 0.0);
                assert_relative_eq!(plus + minus, m.energy_density(&e), epsilon = 1e-9);
            }
        }
        // Pure compression drives no damage with the split.
        let m = models()[0];
        let c = SymTensor2::new(-1e-4, -2e-4, 0.0, 0.0);
        assert_eq!(StressSplit::Spectral.driving_energy(&m, &c), 0.0);
        assert!(StressSplit::Isotropic.driving_energy(&m, &c) > 0.0);
    }
}
