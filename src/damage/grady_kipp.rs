//! Grady–Kipp damage with flaws assigned as Benz & Asphaug (1995) do: a
//! rate law, the one the other SPH study of Koyna (Das et al.) used.

use super::{DamageLaw, EquivalentStrain, FractureMaterial, D_MAX};
use crate::error::{require_positive, Error, Result};
use crate::random::SplitMix64;
use crate::tensor::SymTensor2;
use std::sync::Arc;

/// Grady–Kipp damage: flaws that activate at Weibull-distributed strains
/// and grow cracks at a fraction of the shear wave speed.
///
/// **Flaws.** The material holds `n(ε) = k ε^m` flaws per m³ that activate
/// at strains up to `ε` (`k` in 1/m³, Weibull modulus `m`). When the law
/// is prepared for a body of damageable volume `V` (m³: the particles'
/// areas times a metre of thickness), flaw `j = 1, 2, …` gets the
/// activation strain `ε_j = (j / (k V))^{1/m}` and is given to a particle
/// drawn at random with probability proportional to its volume, from a
/// [`SplitMix64`] stream seeded with `seed`, until every damageable
/// particle holds at least one (about `N ln N` flaws for `N` particles).
/// The same seed and particles give the same flaws on every platform.
///
/// **Growth.** While the equivalent strain `ε` of a particle (the largest
/// principal strain, positive part, unless chosen otherwise) exceeds the
/// activation strains of `n_a` of its `n` flaws,
///
/// `d D^{1/3} / dt = n_a c_g / R_s`,  `D ≤ n_a / n`,  `D ≤ D_MAX`,
///
/// with the crack speed `c_g = f c_s` (`f` = 0.4 unless set,
/// `c_s = sqrt(G / ρ)`) and the particle radius `R_s` = half the crack-band
/// width (the spacing). Damage never heals. The law degrades tension only:
/// the builder requires [`super::StressSplit::Spectral`] with it.
///
/// **Time.** It is a rate law ([`DamageLaw::is_rate_law`]): the damage of
/// a step depends on the step, so it needs an integrator with one force
/// evaluation per step (the builder refuses others). The history variable
/// `κ` of a particle is the activation strain of its weakest flaw, and
/// stays so.
#[derive(Clone)]
pub struct GradyKipp {
    material: FractureMaterial,
    density: f64,
    weibull_k: f64,
    weibull_m: f64,
    seed: u64,
    growth_fraction: f64,
    measure: EquivalentStrain,
    band_width: Option<f64>,
    flaws: Arc<Flaws>,
}

/// Every particle's activation strains, ascending, in one array.
#[derive(Default)]
struct Flaws {
    /// Particle `i`'s flaws are `strain[start[i]..start[i + 1]]`.
    start: Vec<usize>,
    strain: Vec<f64>,
}

impl std::fmt::Debug for GradyKipp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GradyKipp")
            .field("material", &self.material)
            .field("density", &self.density)
            .field("weibull_k", &self.weibull_k)
            .field("weibull_m", &self.weibull_m)
            .field("seed", &self.seed)
            .field("growth_fraction", &self.growth_fraction)
            .field("measure", &self.measure)
            .field("band_width", &self.band_width)
            .field("flaws", &self.flaws.strain.len())
            .finish()
    }
}

impl GradyKipp {
    /// The law for `material` (its `E` and `ν`) at `density` (kg/m³), with
    /// Weibull constants `weibull_k` (flaws per m³ at unit strain) and
    /// `weibull_m`, flaws drawn from `seed`.
    pub fn new(
        material: FractureMaterial,
        density: f64,
        weibull_k: f64,
        weibull_m: f64,
        seed: u64,
    ) -> Result<Self> {
        material.validate()?;
        require_positive("density", density)?;
        require_positive("Weibull k", weibull_k)?;
        require_positive("Weibull m", weibull_m)?;
        Ok(Self {
            material,
            density,
            weibull_k,
            weibull_m,
            seed,
            growth_fraction: 0.4,
            measure: EquivalentStrain::Rankine,
            band_width: None,
            flaws: Arc::new(Flaws::default()),
        })
    }

    /// The law whose Weibull `k` puts, with probability ½, a flaw below the
    /// threshold strain `f_t / E` into a volume `reference_volume` (m³):
    /// `k = ln 2 / (V_ref (f_t/E)^m)`. Smaller volumes are then stronger,
    /// as `V^{-1/m}` (the Weibull size effect).
    pub fn calibrated(
        material: FractureMaterial,
        density: f64,
        weibull_m: f64,
        reference_volume: f64,
        seed: u64,
    ) -> Result<Self> {
        require_positive("Weibull m", weibull_m)?;
        require_positive("reference volume", reference_volume)?;
        material.validate()?;
        let k = std::f64::consts::LN_2 / (reference_volume * material.threshold().powf(weibull_m));
        if !(k.is_finite() && k > 0.0) {
            return Err(Error::invalid(
                "Weibull m",
                weibull_m,
                format!("gives k = {k} flaws per m³, not a positive finite number"),
            ));
        }
        Self::new(material, density, k, weibull_m, seed)
    }

    /// The same law with crack speed `fraction` times the shear wave speed,
    /// `fraction` in `(0, 1]` (0.4 unless set).
    pub fn with_growth_fraction(mut self, fraction: f64) -> Result<Self> {
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(Error::invalid(
                "crack-growth fraction",
                fraction,
                "must lie in (0, 1]: cracks grow no faster than shear waves",
            ));
        }
        self.growth_fraction = fraction;
        Ok(self)
    }

    /// The same law driven by another equivalent strain.
    pub fn with_equivalent_strain(mut self, measure: EquivalentStrain) -> Self {
        self.measure = measure;
        self
    }

    /// Weibull `k` (flaws per m³ at unit strain).
    pub fn weibull_k(&self) -> f64 {
        self.weibull_k
    }

    /// Weibull modulus `m`.
    pub fn weibull_m(&self) -> f64 {
        self.weibull_m
    }

    /// The seed of the flaws.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Crack speed `c_g = f sqrt(G / ρ)` (m/s).
    pub fn crack_speed(&self) -> f64 {
        let m = &self.material;
        let g = m.young_modulus / (2.0 * (1.0 + m.poisson_ratio));
        self.growth_fraction * (g / self.density).sqrt()
    }

    /// The activation strains (dimensionless, ascending) of particle `i`'s
    /// flaws; empty before [`DamageLaw::for_particles`] and for a particle
    /// that may not damage.
    pub fn flaws_of(&self, i: usize) -> &[f64] {
        let f = &self.flaws;
        match (f.start.get(i), f.start.get(i + 1)) {
            (Some(&a), Some(&b)) => &f.strain[a..b],
            _ => &[],
        }
    }

    /// Number of flaws assigned in all.
    pub fn flaw_count(&self) -> usize {
        self.flaws.strain.len()
    }

    /// Assigns the flaws to particles of volumes `volume` (m²: m³ per metre
    /// of thickness), those with `can_damage[i] == false` excluded
    /// (`can_damage` as long as `volume`, which the caller checks).
    fn assign(&self, volume: &[f64], can_damage: Option<&[bool]>) -> Result<Flaws> {
        let n = volume.len();
        let damageable = |i: usize| can_damage.is_none_or(|c| c[i]);
        let mut cumulative = Vec::new();
        let mut owner = Vec::new();
        let mut total = 0.0;
        for (i, &v) in volume.iter().enumerate() {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    "particle volume",
                    v,
                    format!("of particle {i} must be positive and finite"),
                ));
            }
            if damageable(i) {
                total += v;
                cumulative.push(total);
                owner.push(i);
            }
        }
        let n_d = owner.len();
        if n_d == 0 {
            return Ok(Flaws {
                start: vec![0; n + 1],
                strain: Vec::new(),
            });
        }
        // Every particle holds a flaw after about n ln n draws; the limit
        // is reached with a probability below n e^{-30}.
        let limit = (n_d as f64 * ((n_d as f64).ln() + 30.0)) as usize + 100;
        let mut rng = SplitMix64(self.seed);
        let mut drawn: Vec<(usize, f64)> = Vec::new();
        let mut held = vec![false; n];
        let mut covered = 0;
        let per_strain = 1.0 / (self.weibull_k * total);
        while covered < n_d {
            if drawn.len() >= limit {
                return Err(Error::IncompatibleParts(format!(
                    "Grady–Kipp: {limit} flaws left a particle without one (seed {})",
                    self.seed
                )));
            }
            let j = drawn.len() + 1;
            let at = rng.uniform() * total;
            let slot = cumulative.partition_point(|&c| c <= at).min(n_d - 1);
            let i = owner[slot];
            drawn.push((i, (j as f64 * per_strain).powf(1.0 / self.weibull_m)));
            if !held[i] {
                held[i] = true;
                covered += 1;
            }
        }
        let mut start = vec![0usize; n + 1];
        for &(i, _) in &drawn {
            start[i + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut next = start.clone();
        let mut strain = vec![0.0; drawn.len()];
        // Drawn in ascending strain, so each particle's run stays ascending.
        for &(i, e) in &drawn {
            strain[next[i]] = e;
            next[i] += 1;
        }
        Ok(Flaws { start, strain })
    }
}

impl DamageLaw for GradyKipp {
    const ACTIVE: bool = true;

    fn name(&self) -> &'static str {
        "grady-kipp"
    }

    fn with_band_width(mut self, h: f64) -> Result<Self> {
        require_positive("crack-band width", h)?;
        self.band_width = Some(h);
        Ok(self)
    }

    fn for_particles(mut self, volume: &[f64], can_damage: Option<&[bool]>) -> Result<Self> {
        if let Some(c) = can_damage {
            if c.len() != volume.len() {
                return Err(Error::IncompatibleParts(format!(
                    "{} damage flags for {} particles",
                    c.len(),
                    volume.len()
                )));
            }
        }
        self.flaws = Arc::new(self.assign(volume, can_damage)?);
        Ok(self)
    }

    fn initial_kappa(&self, particle: usize) -> f64 {
        self.flaws_of(particle)
            .first()
            .copied()
            .unwrap_or_else(|| self.threshold())
    }

    #[inline]
    fn equivalent_strain(&self, strain: &SymTensor2) -> f64 {
        self.material.equivalent_strain_by(self.measure, strain)
    }

    #[inline]
    fn exceeds(&self, strain: &SymTensor2, kappa: f64) -> bool {
        self.material.exceeds_by(self.measure, strain, kappa)
    }

    fn advance(
        &self,
        particle: usize,
        kappa: f64,
        damage: f64,
        strain: &SymTensor2,
        dt: f64,
    ) -> (f64, f64) {
        let flaws = self.flaws_of(particle);
        let e = self.equivalent_strain(strain);
        let active = flaws.partition_point(|&s| s < e);
        let radius = 0.5 * self.band_width.unwrap_or(f64::INFINITY);
        if active == 0 || dt.is_nan() || dt <= 0.0 {
            return (kappa, damage);
        }
        let grown = damage.cbrt() + active as f64 * self.crack_speed() / radius * dt;
        let cap = (active as f64 / flaws.len() as f64).min(D_MAX);
        (kappa, grown.powi(3).min(cap).max(damage))
    }

    /// Not a function of `κ` for this rate law: NaN.
    fn damage(&self, _kappa: f64) -> f64 {
        f64::NAN
    }

    /// The strain at which a particle of the crack-band width's volume
    /// (`h²` times a metre) holds, with probability ½, an active flaw:
    /// `(ln 2 / (k h²))^{1/m}` (with `h` = 1 m before the width is set).
    fn threshold(&self) -> f64 {
        let h = self.band_width.unwrap_or(1.0);
        (std::f64::consts::LN_2 / (self.weibull_k * h * h)).powf(1.0 / self.weibull_m)
    }

    fn is_rate_law(&self) -> bool {
        true
    }

    fn degrades_tension_only(&self) -> bool {
        true
    }

    fn elastic_constants(&self) -> Option<(f64, f64)> {
        Some((self.material.young_modulus, self.material.poisson_ratio))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(seed: u64) -> GradyKipp {
        GradyKipp::calibrated(FractureMaterial::koyna_concrete(), 2630.0, 9.0, 1.0, seed)
            .unwrap()
            .with_band_width(1.0)
            .unwrap()
    }

    #[test]
    fn every_damageable_particle_holds_ascending_flaws_and_the_others_none() {
        let n = 500;
        let can: Vec<bool> = (0..n).map(|i| i % 5 != 0).collect();
        let l = law(3).for_particles(&vec![1.0; n], Some(&can)).unwrap();
        for i in 0..n {
            let f = l.flaws_of(i);
            assert_eq!(f.is_empty(), !can[i], "particle {i}");
            assert!(f.windows(2).all(|w| w[0] < w[1]));
        }
        // About N ln N flaws for N = 400 particles (2 400), coupon-collector.
        let count = l.flaw_count() as f64;
        assert!((1500.0..5000.0).contains(&count), "{count}");
    }

    #[test]
    fn damage_grows_at_the_crack_speed_over_the_radius_per_active_flaw() {
        let l = law(5).for_particles(&[1.0; 4], None).unwrap();
        let f = l.flaws_of(0).to_vec();
        assert!(f.len() >= 2);
        // Between the first and the second activation strain one flaw is
        // active: D^{1/3} grows by c_g dt / R_s, up to the cap 1/n.
        let e = 0.5 * (f[0] + f[1]);
        let strain = SymTensor2::new(e, 0.0, 0.0, 0.0);
        let dt = 1e-6;
        let (k, d) = l.advance(0, l.initial_kappa(0), 0.0, &strain, dt);
        assert_eq!(k, f[0]);
        let expected = (l.crack_speed() * dt / 0.5).powi(3);
        assert!(
            (d - expected).abs() <= 1e-12 * expected,
            "{d} vs {expected}"
        );
        let (_, capped) = l.advance(0, k, 0.0, &strain, 1.0);
        assert_eq!(capped, 1.0 / f.len() as f64);
        // Below the weakest flaw, or in compression, nothing grows.
        let weak = SymTensor2::new(0.9 * f[0], 0.0, 0.0, 0.0);
        assert_eq!(l.advance(0, k, 0.2, &weak, dt).1, 0.2);
        assert_eq!(l.advance(0, k, 0.2, &(strain * -1.0), dt).1, 0.2);
    }

    #[test]
    fn bad_constants_are_refused() {
        let m = FractureMaterial::koyna_concrete();
        assert!(GradyKipp::new(m, 2630.0, -1.0, 9.0, 0).is_err());
        assert!(GradyKipp::new(m, 2630.0, 1e30, 0.0, 0).is_err());
        assert!(GradyKipp::new(m, 0.0, 1e30, 9.0, 0).is_err());
        assert!(law(0).with_growth_fraction(1.5).is_err());
        assert!(law(0).for_particles(&[1.0, -1.0], None).is_err());
        assert!(law(0).for_particles(&[1.0, 1.0], Some(&[true])).is_err());
    }
}
