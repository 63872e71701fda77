//! The 1D crack-band bar (docs/validation.md, "Cases with known answers").

use crate::damage::{step, DamageLaw, FractureMaterial};
use crate::error::{require_positive, Error, Result};
use crate::tensor::SymTensor2;
use serde::Serialize;

/// The result of pulling a bar apart.
#[derive(Debug, Clone, Serialize)]
pub struct BarResult {
    /// Number of particles along the bar.
    pub particles: usize,
    /// Particle spacing = crack-band width (m).
    pub band_width: f64,
    /// Energy dissipated per unit cross-section (J/m²).
    pub dissipated: f64,
    /// `dissipated / G_f`.
    pub ratio: f64,
    /// Peak stress (Pa).
    pub peak_stress: f64,
    /// Bar stress (Pa) against elongation (m), for charts.
    pub curve: Vec<(f64, f64)>,
}

/// Pulls a bar of `n` particles in series (length `length` m, unit
/// cross-section, uniaxial stress) quasi-statically apart, one particle
/// 1 % weaker in tension, each particle a crack band of width
/// `length / n`. `make_law` builds the damage law for a material (it is
/// called for the bar's material and the weak particle's); `band_width`
/// overrides the band width the laws get (the spacing when `None`: the
/// regularised case).
///
/// Equilibrium gives one stress along the bar. The weak particle's strain
/// is driven monotonically to complete softening (damage at its cap); the
/// others, never above their strength, stay elastic and give back what
/// they stored. The dissipated energy is the work of the softening
/// particle, `dx ∫ σ dε`.
pub fn pull_bar<D: DamageLaw>(
    material: FractureMaterial,
    make_law: impl Fn(FractureMaterial) -> Result<D>,
    n: usize,
    length: f64,
    band_width: Option<f64>,
) -> Result<BarResult> {
    require_positive("length", length)?;
    if n < 2 {
        return Err(Error::invalid(
            "particles",
            n,
            "a bar needs at least 2 particles",
        ));
    }
    let dx = length / n as f64;
    let h = band_width.unwrap_or(dx);
    let mut weak = material;
    weak.tensile_strength *= 0.99;
    let law = make_law(weak)?.with_band_width(h)?;
    if law.is_rate_law() {
        return Err(Error::IncompatibleParts(format!(
            "the quasi-static bar needs a history law, and {} is a rate law",
            law.name()
        )));
    }
    let e = material.young_modulus;
    let mut peak: f64 = 0.0;
    let mut curve = Vec::new();
    let mut k = 0;
    let work = walk_softening(
        &law,
        e,
        material.poisson_ratio,
        StrainPath::UniaxialStress,
        |eps, sigma| {
            peak = peak.max(sigma);
            k += 1;
            if k % 200 == 0 {
                // Elongation: the weak particle's strain plus the elastic rest.
                curve.push((eps * dx + sigma / e * (length - dx), sigma));
            }
        },
    );
    // The tail beyond the cap, where the stress decays exponentially with
    // the strain, is not dissipated: its share is below 1 % for the
    // spacings the bar is meant for (dx ≳ ℓ_ch / 3).
    let dissipated = work * dx;
    Ok(BarResult {
        particles: n,
        band_width: h,
        dissipated,
        ratio: dissipated / material.fracture_energy,
        peak_stress: peak,
        curve,
    })
}

/// A monotonic strain path for [`softening_work`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum StrainPath {
    /// Uniaxial stress (a free bar): `ε = ε (1, -ν, -ν)`.
    UniaxialStress,
    /// Uniaxial strain in plane strain (a crack band held by the material
    /// on either side): `ε = ε (0, 1, 0)` along the opening.
    UniaxialStrain,
}

/// Work per unit volume (J/m³) that a particle absorbs along `path` until
/// `law` reaches its damage cap: the energy its crack band dissipates per
/// unit volume. For uniaxial stress this is `G_f/h + f_t²/(2E)`
/// (Kurumatani) or `G_f/h` (Oliver), less the tail beyond the cap. NaN for
/// a rate law, whose damage does not follow from the strain path alone.
pub fn softening_work<D: DamageLaw>(law: &D, young: f64, poisson: f64, path: StrainPath) -> f64 {
    if law.is_rate_law() {
        return f64::NAN;
    }
    walk_softening(law, young, poisson, path, |_, _| {})
}

/// Drives one particle along `path` until its damage cap, calling
/// `visit(strain, stress)` at each increment, and returns the work per unit
/// volume (J/m³). The strain rises linearly to the damage threshold, then
/// geometrically (1e-4 per increment) through the softening.
fn walk_softening<D: DamageLaw>(
    law: &D,
    young: f64,
    poisson: f64,
    path: StrainPath,
    mut visit: impl FnMut(f64, f64),
) -> f64 {
    let nu = poisson;
    let lambda = young * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let mu = young / (2.0 * (1.0 + nu));
    let (strain, modulus): (Box<dyn Fn(f64) -> SymTensor2>, f64) = match path {
        StrainPath::UniaxialStress => (
            Box::new(move |e| SymTensor2::new(e, -nu * e, 0.0, -nu * e)),
            young,
        ),
        StrainPath::UniaxialStrain => (
            Box::new(|e| SymTensor2::new(0.0, e, 0.0, 0.0)),
            lambda + 2.0 * mu,
        ),
    };
    // Strain at which damage starts along this path.
    let start = law.threshold() / law.equivalent_strain(&strain(1.0)).max(1e-300);
    let (mut kappa, mut d) = (law.threshold(), 0.0);
    let (mut work, mut e_prev, mut s_prev) = (0.0, 0.0, 0.0);
    let mut s = 0;
    loop {
        s += 1;
        let e = if s <= 1000 {
            start * s as f64 / 1000.0
        } else {
            start * (1.0_f64 + 1e-4).powi(s - 1000)
        };
        let (k1, d1) = step(law, kappa, d, &strain(e));
        kappa = k1;
        d = d1;
        let sigma = (1.0 - d) * modulus * e;
        work += 0.5 * (sigma + s_prev) * (e - e_prev);
        visit(e, sigma);
        e_prev = e;
        s_prev = sigma;
        if d >= crate::damage::D_MAX || s > 2_000_000 {
            return work;
        }
    }
}
