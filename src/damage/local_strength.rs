//! A damage law whose particles each have their own strength: a weak
//! layer (a dam–rock interface, a lift joint) inside one material.

use super::DamageLaw;
use crate::error::{Error, Result};
use crate::tensor::SymTensor2;
use std::sync::Arc;

/// The law `L` with a strength factor `s_i > 0` for each particle: particle
/// `i` sees its strain as `ε / s_i`. Its history `κ` is kept in the
/// particle's own strain, so it starts at `s_i κ0` and the damage test is
/// the inner law's; the damage is `L`'s damage of `κ / s_i`.
///
/// The equivalent strains of this crate are homogeneous of degree one
/// (`ε_eq(ε / s) = ε_eq(ε) / s`), so a particle with factor `s` has the
/// tensile strength `s f_t` (Pa) and, under a history law whose
/// softening is a function of `κ`, the fracture energy `s² G_f` (J/m²).
/// A law whose damage test is not `ε_eq > κ` needs its own per-particle
/// strength instead.
///
/// With no factors (or every factor 1) every answer is the inner law's,
/// bit for bit.
#[derive(Debug, Clone)]
pub struct LocalStrength<L> {
    inner: L,
    /// Strength factor of each particle; empty: 1 for all.
    factors: Arc<[f64]>,
}

impl<L: DamageLaw> LocalStrength<L> {
    /// `inner` with strength factor `factors[i]` for particle `i` (empty:
    /// 1 for every particle). Refuses a factor that is not finite and
    /// positive; the builder refuses a list whose length is not the
    /// number of particles.
    pub fn new(inner: L, factors: Vec<f64>) -> Result<Self> {
        if let Some((i, s)) = factors
            .iter()
            .enumerate()
            .find(|(_, s)| !(s.is_finite() && **s > 0.0))
        {
            return Err(Error::InvalidParameter {
                name: "strength factor",
                value: s.to_string(),
                reason: format!("of particle {i} must be finite and positive"),
            });
        }
        Ok(Self {
            inner,
            factors: factors.into(),
        })
    }

    /// `inner` with every particle's own strength (factor 1).
    pub fn uniform(inner: L) -> Self {
        Self {
            inner,
            factors: Arc::from(Vec::new()),
        }
    }

    /// The law every particle follows in its own strain.
    pub fn inner(&self) -> &L {
        &self.inner
    }

    /// Strength factor of particle `i` (1 without factors).
    #[inline]
    pub fn factor(&self, i: usize) -> f64 {
        self.factors.get(i).copied().unwrap_or(1.0)
    }
}

impl<L: DamageLaw> DamageLaw for LocalStrength<L> {
    const ACTIVE: bool = L::ACTIVE;

    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn with_band_width(mut self, h: f64) -> Result<Self> {
        self.inner = self.inner.with_band_width(h)?;
        Ok(self)
    }

    #[inline]
    fn equivalent_strain(&self, strain: &SymTensor2) -> f64 {
        self.inner.equivalent_strain(strain)
    }

    // `ε_eq(ε / s) > κ / s` is `ε_eq(ε) > κ`: the inner test, unscaled.
    #[inline]
    fn exceeds(&self, strain: &SymTensor2, kappa: f64) -> bool {
        self.inner.exceeds(strain, kappa)
    }

    #[inline(always)]
    fn exceeds_x4(&self, strain: [[f64; 4]; 4], kappa: [f64; 4]) -> [bool; 4] {
        self.inner.exceeds_x4(strain, kappa)
    }

    /// The inner law's damage: only right for particles of factor 1 (the
    /// formulations call [`DamageLaw::advance`], which knows the particle).
    #[inline]
    fn damage(&self, kappa: f64) -> f64 {
        self.inner.damage(kappa)
    }

    #[inline]
    fn advance(
        &self,
        particle: usize,
        kappa: f64,
        damage: f64,
        strain: &SymTensor2,
        dt: f64,
    ) -> (f64, f64) {
        let s = self.factor(particle);
        if s == 1.0 {
            return self.inner.advance(particle, kappa, damage, strain, dt);
        }
        let (k, d) = self
            .inner
            .advance(particle, kappa / s, damage, &(*strain * (1.0 / s)), dt);
        (k * s, d)
    }

    fn for_particles(mut self, volume: &[f64], can_damage: Option<&[bool]>) -> Result<Self> {
        if !self.factors.is_empty() && self.factors.len() != volume.len() {
            return Err(Error::IncompatibleParts(format!(
                "{} strength factors for {} particles",
                self.factors.len(),
                volume.len()
            )));
        }
        self.inner = self.inner.for_particles(volume, can_damage)?;
        Ok(self)
    }

    fn initial_kappa(&self, particle: usize) -> f64 {
        self.factor(particle) * self.inner.initial_kappa(particle)
    }

    fn is_rate_law(&self) -> bool {
        self.inner.is_rate_law()
    }

    fn degrades_tension_only(&self) -> bool {
        self.inner.degrades_tension_only()
    }

    fn threshold(&self) -> f64 {
        self.inner.threshold()
    }

    fn elastic_constants(&self) -> Option<(f64, f64)> {
        self.inner.elastic_constants()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damage::{FractureMaterial, Kurumatani};

    fn kurumatani() -> Kurumatani {
        Kurumatani::new(FractureMaterial::koyna_concrete())
            .unwrap()
            .with_band_width(0.5)
            .unwrap()
    }

    fn uniaxial(e: f64) -> SymTensor2 {
        SymTensor2::new(e, 0.0, 0.0, 0.0)
    }

    /// Energy (J/m³) a particle dissipates when pulled uniaxially to full
    /// damage: `∫ σ dε` with `σ = (1 - D) E ε`, less the elastic energy
    /// left, in small strain steps.
    fn dissipated(law: &LocalStrength<Kurumatani>, particle: usize) -> f64 {
        let e_mod = FractureMaterial::koyna_concrete().young_modulus;
        let (mut kappa, mut d) = (law.initial_kappa(particle), 0.0);
        let (mut work, mut eps) = (0.0, 0.0);
        let step = 1e-8;
        let mut sigma_old = 0.0;
        while d < 0.998 {
            eps += step;
            if law.exceeds(&uniaxial(eps), kappa) {
                (kappa, d) = law.advance(particle, kappa, d, &uniaxial(eps), 1e-6);
            }
            let sigma = (1.0 - d) * e_mod * eps;
            work += 0.5 * (sigma + sigma_old) * step;
            sigma_old = sigma;
        }
        work - 0.5 * sigma_old * eps
    }

    #[test]
    fn factor_one_answers_as_the_inner_law_bit_for_bit() {
        let inner = kurumatani();
        let law = LocalStrength::new(inner, vec![1.0, 1.0]).unwrap();
        let plain = LocalStrength::uniform(inner);
        for k in 1..40 {
            let e = SymTensor2::new(2e-5 * k as f64, -3e-6 * k as f64, 1e-5, 0.0);
            let kappa = inner.initial_kappa(0);
            let want = inner.advance(0, kappa, 0.1, &e, 1e-6);
            assert_eq!(law.advance(1, kappa, 0.1, &e, 1e-6), want);
            assert_eq!(plain.advance(7, kappa, 0.1, &e, 1e-6), want);
            assert_eq!(law.exceeds(&e, kappa), inner.exceeds(&e, kappa));
        }
        assert_eq!(law.initial_kappa(0), inner.initial_kappa(0));
    }

    #[test]
    fn a_weak_particle_has_its_strength_and_the_square_of_its_fracture_energy() {
        let law = LocalStrength::new(kurumatani(), vec![1.0, 0.5]).unwrap();
        let k0 = law.threshold();
        // The equivalent strain is homogeneous: `c e` for a pull `e`.
        let c = law.equivalent_strain(&uniaxial(1.0));
        // Damage starts at half the threshold in particle 1 only.
        let just_over = uniaxial(0.5 * k0 * 1.001 / c);
        assert!(law.exceeds(&just_over, law.initial_kappa(1)));
        assert!(!law.exceeds(&just_over, law.initial_kappa(0)));
        let pull = uniaxial(0.6 * k0 / c);
        let (k, d) = law.advance(1, law.initial_kappa(1), 0.0, &pull, 1e-6);
        assert!((k - 0.6 * k0).abs() < 1e-15, "{k} vs {}", 0.6 * k0);
        let want = kurumatani().damage(1.2 * k0);
        assert!(want > 0.0 && (d - want).abs() < 1e-12, "{d} vs {want}");
        // The energy dissipated per unit volume falls with the square.
        let ratio = dissipated(&law, 1) / dissipated(&law, 0);
        assert!((ratio - 0.25).abs() < 0.005, "energy ratio {ratio}");
    }

    #[test]
    fn bad_factors_and_a_wrong_count_are_refused() {
        assert!(LocalStrength::new(kurumatani(), vec![1.0, 0.0]).is_err());
        assert!(LocalStrength::new(kurumatani(), vec![f64::NAN]).is_err());
        assert!(LocalStrength::new(kurumatani(), vec![-0.5]).is_err());
        let law = LocalStrength::new(kurumatani(), vec![1.0, 0.5]).unwrap();
        assert!(law.clone().for_particles(&[1.0; 3], None).is_err());
        assert!(law.for_particles(&[1.0; 2], None).is_ok());
        assert!(LocalStrength::uniform(kurumatani())
            .for_particles(&[1.0; 3], None)
            .is_ok());
    }
}
