//! Equivalent strains.

use crate::tensor::SymTensor2;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
