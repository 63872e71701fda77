//! Per-particle damage state: history variable, damage, dissipated energy.

use super::{DamageLaw, StressSplit};
use crate::material::Constitutive;
use crate::parallel;
use crate::tensor::SymTensor2;

/// The damage state of every particle.
///
/// `κ` only grows (no healing); the damage follows from it; the dissipated
/// energy accumulates `Y ΔD V` with the energy release rate
/// `Y = ½ ε : C : ε` of the undamaged material.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DamageHistory {
    /// History variable `κ` (largest equivalent strain seen).
    pub kappa: Vec<f64>,
    /// Damage `D` of each particle.
    pub damage: Vec<f64>,
    /// Energy dissipated by each particle (J per metre of thickness).
    pub dissipated: Vec<f64>,
}

impl DamageHistory {
    /// Checks a state read from a file: `n` particles in every array, `κ`
    /// finite and non-negative, damage in `[0, 1]`, dissipated energy finite
    /// and non-negative. Errors name the first particle that is not.
    pub fn check_state(&self, n: usize) -> crate::error::Result<()> {
        let bad = |what: String| {
            Err(crate::error::Error::IncompatibleParts(format!(
                "the checkpoint's damage state {what}"
            )))
        };
        for (name, len) in [
            ("kappa", self.kappa.len()),
            ("damage", self.damage.len()),
            ("dissipated", self.dissipated.len()),
        ] {
            if len != n {
                return bad(format!("has {len} `{name}` entries for {n} particles"));
            }
        }
        for i in 0..n {
            let (k, d, e) = (self.kappa[i], self.damage[i], self.dissipated[i]);
            if !(k.is_finite() && k >= 0.0 && (0.0..=1.0).contains(&d) && e.is_finite() && e >= 0.0)
            {
                return bad(format!(
                    "has κ = {k}, D = {d}, dissipated {e} J/m at particle {i}: \
                     κ and the energy must be finite and non-negative, D in [0, 1]"
                ));
            }
        }
        Ok(())
    }

    /// Undamaged state for `n` particles with threshold `kappa0`.
    pub fn new(n: usize, kappa0: f64) -> Self {
        Self {
            kappa: vec![kappa0; n],
            damage: vec![0.0; n],
            dissipated: vec![0.0; n],
        }
    }

    /// Undamaged state for `n` particles, each with the history variable
    /// `law` starts it with ([`DamageLaw::initial_kappa`]).
    pub fn for_law<D: DamageLaw>(law: &D, n: usize) -> Self {
        Self {
            kappa: (0..n).map(|i| law.initial_kappa(i)).collect(),
            ..Self::new(n, 0.0)
        }
    }

    /// Updates particle `i` for its full strain `strain` over a step of
    /// `dt` (s), undamaged energy density `y` (J/m³) and volume `volume`
    /// (m²); returns the damage.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn update<D: DamageLaw>(
        &mut self,
        law: &D,
        i: usize,
        strain: &SymTensor2,
        dt: f64,
        y: f64,
        volume: f64,
    ) -> f64 {
        let (k, d) = law.advance(i, self.kappa[i], self.damage[i], strain, dt);
        self.dissipated[i] += y * (d - self.damage[i]) * volume;
        self.kappa[i] = k;
        self.damage[i] = d;
        d
    }

    /// Updates every particle from its in-plane small strain `strain[i]`
    /// (the out-of-plane part follows from `material`'s plane condition)
    /// over a step of `dt` (s) and volume `volume(i)` (m²), in parallel; particles with
    /// `can_damage[i] == false` stay undamaged. The dissipated energy
    /// counts the energy that `split` lets damage release.
    #[allow(clippy::too_many_arguments)]
    pub fn update_all<D, C, V>(
        &mut self,
        law: &D,
        material: &C,
        split: StressSplit,
        strain: &[SymTensor2],
        dt: f64,
        volume: V,
        can_damage: Option<&[bool]>,
    ) where
        D: DamageLaw,
        C: Constitutive,
        V: Fn(usize) -> f64 + Sync + Send,
    {
        let mut kappa = std::mem::take(&mut self.kappa);
        let mut damage = std::mem::take(&mut self.damage);
        let mut dissipated = std::mem::take(&mut self.dissipated);
        parallel::fill3(&mut kappa, &mut damage, &mut dissipated, |i, k, d, w| {
            if can_damage.is_some_and(|c| !c[i]) {
                return;
            }
            advance_particle(
                law,
                material,
                split,
                &strain[i],
                (i, dt),
                volume(i),
                k,
                d,
                w,
            );
        });
        self.kappa = kappa;
        self.damage = damage;
        self.dissipated = dissipated;
    }

    /// Total dissipated energy (J per metre of thickness).
    pub fn total_dissipated(&self) -> f64 {
        self.dissipated.iter().sum()
    }
}

/// Updates one particle's history `kappa`, damage `damage` and dissipated
/// energy `dissipated` (J/m) for its in-plane small strain `strain`, its
/// index and the step `at = (particle, dt)` (dt in s) and volume `volume` (m²);
/// returns whether the damage changed. The energy
/// dissipated is `split`'s driving energy times the damage increment.
///
/// The common case, a strain that does not raise the history variable, is
/// a test inlined into the caller; the update itself is out of line.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn advance_particle<D: DamageLaw, C: Constitutive>(
    law: &D,
    material: &C,
    split: StressSplit,
    strain: &SymTensor2,
    at: (usize, f64),
    volume: f64,
    kappa: &mut f64,
    damage: &mut f64,
    dissipated: &mut f64,
) -> bool {
    if !law.exceeds(&material.full_strain(strain), *kappa) {
        // No growth of the history variable: `D(κ)` is unchanged, and the
        // damage with it.
        return false;
    }
    grow_damage(
        law, material, split, strain, at, volume, kappa, damage, dissipated,
    )
}

/// [`advance_particle`] once the strain is known to raise `kappa`.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn grow_damage<D: DamageLaw, C: Constitutive>(
    law: &D,
    material: &C,
    split: StressSplit,
    strain: &SymTensor2,
    at: (usize, f64),
    volume: f64,
    kappa: &mut f64,
    damage: &mut f64,
    dissipated: &mut f64,
) -> bool {
    let full = material.full_strain(strain);
    let (k1, d1) = law.advance(at.0, *kappa, *damage, &full, at.1);
    *dissipated += split.driving_energy(material, strain) * (d1 - *damage) * volume;
    let changed = d1 != *damage;
    *kappa = k1;
    *damage = d1;
    changed
}

/// One update of a history law's `(κ, D)` for a strain: `κ ← max(κ,
/// ε_eq)`, `D = D(κ)`, never below the previous damage
/// ([`DamageLaw::advance`] of particle 0 over no time; a rate law's damage
/// does not grow in it).
#[inline]
pub fn step<D: DamageLaw>(law: &D, kappa: f64, damage: f64, strain: &SymTensor2) -> (f64, f64) {
    law.advance(0, kappa, damage, strain, 0.0)
}
