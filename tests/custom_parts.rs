//! Every part a simulation is built from can be written outside the crate:
//! this file implements a kernel, a constitutive model, an equation of
//! state, a damage law, a bond store, a neighbour search and a time
//! integrator of its own,
//! using only the public API, runs a simulation with each, and checks a
//! physical answer against the built-in part or a known value.
//!
//! The physical answer for the elastic parts is the first bending period of
//! the oscillating plate of Gray, Monaghan & Swift (2001), whose plane-strain
//! continuum value is 0.2552 s.

use sph_fracture::bonds::{BondDamageRule, BondStore};
use sph_fracture::damage::{DamageLaw, FractureMaterial, Kurumatani, D_MAX};
use sph_fracture::formulation::{FormulationSpec, TotalLagrangian, UlStress, UpdatedLagrangian};
use sph_fracture::glam::DVec2;
use sph_fracture::integrator::{Leapfrog, System, TimeIntegrator, TimeStep};
use sph_fracture::kernel::{CubicSpline, Dimension, Kernel, WendlandC2};
use sph_fracture::material::{
    Constitutive, ElasticMaterial, EquationOfState, LinearElastic, LinearEos, PlaneCondition,
};
use sph_fracture::neighbour::{CellGrid, NeighbourList, NeighbourSearch};
use sph_fracture::prelude::*;
use sph_fracture::scenes::{
    period_from_crossings, pull_bar, NotchedPlate, OscillatingPlate, PlateLattice,
};
use sph_fracture::{Result, SimulationBuilder, SymTensor2};

// ---------------------------------------------------------------- parts

/// Wendland C2 in 2D, written from its formula: support `2h`,
/// `W = 7/(4π h²) (1 - q/2)⁴ (1 + 2q)`.
#[derive(Debug, Clone, Copy)]
struct MyWendland {
    h: f64,
}

impl Kernel for MyWendland {
    fn smoothing_length(&self) -> f64 {
        self.h
    }
    fn support_radius(&self) -> f64 {
        2.0 * self.h
    }
    fn value(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q >= 2.0 {
            return 0.0;
        }
        let norm = 7.0 / (4.0 * std::f64::consts::PI * self.h * self.h);
        norm * (1.0 - 0.5 * q).powi(4) * (1.0 + 2.0 * q)
    }
    fn derivative(&self, r: f64) -> f64 {
        // d/dr of (1 - q/2)⁴ (1 + 2q) = -5 q (1 - q/2)³ / h.
        let q = r / self.h;
        if q >= 2.0 {
            return 0.0;
        }
        let norm = 7.0 / (4.0 * std::f64::consts::PI * self.h * self.h);
        -norm * 5.0 * q * (1.0 - 0.5 * q).powi(3) / self.h
    }
}

/// Hooke's law in plane strain, written from the Lamé constants.
#[derive(Debug, Clone, Copy)]
struct MyHooke {
    lambda: f64,
    mu: f64,
    density: f64,
    young_modulus: f64,
    poisson_ratio: f64,
}

impl MyHooke {
    fn new(m: ElasticMaterial) -> Self {
        let (e, nu) = (m.young_modulus, m.poisson_ratio);
        Self {
            lambda: e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            mu: e / (2.0 * (1.0 + nu)),
            density: m.density,
            young_modulus: e,
            poisson_ratio: nu,
        }
    }
}

impl Constitutive for MyHooke {
    fn stress(&self, e: &SymTensor2) -> SymTensor2 {
        let tr = e.xx + e.yy;
        SymTensor2::new(
            self.lambda * tr + 2.0 * self.mu * e.xx,
            self.lambda * tr + 2.0 * self.mu * e.yy,
            2.0 * self.mu * e.xy,
            self.lambda * tr,
        )
    }
    fn density(&self) -> f64 {
        self.density
    }
    fn shear_modulus(&self) -> f64 {
        self.mu
    }
    fn bulk_modulus(&self) -> f64 {
        self.young_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))
    }
    fn p_wave_modulus(&self) -> f64 {
        self.lambda + 2.0 * self.mu
    }
    fn plane(&self) -> PlaneCondition {
        PlaneCondition::Strain
    }
    fn full_strain(&self, e: &SymTensor2) -> SymTensor2 {
        SymTensor2::new(e.xx, e.yy, e.xy, 0.0)
    }
}

/// A linear equation of state `p = c² (ρ - ρ0)` of a given sound speed.
#[derive(Debug, Clone, Copy)]
struct MyEos {
    c: f64,
    rho0: f64,
}

impl EquationOfState for MyEos {
    fn pressure(&self, rho: f64) -> f64 {
        self.c * self.c * (rho - self.rho0)
    }
    fn sound_speed(&self, _rho: f64) -> f64 {
        self.c
    }
    fn reference_density(&self) -> f64 {
        self.rho0
    }
}

/// Rankine damage: the equivalent strain is the largest principal strain,
/// softening linear in stress down to zero at `ε_f = 2 G_f / (f_t h)` over
/// the crack band `h`, so that a band dissipates `G_f` per unit area.
#[derive(Debug, Clone, Copy)]
struct LinearSoftening {
    material: FractureMaterial,
    eps_f: f64,
}

impl LinearSoftening {
    fn new(material: FractureMaterial) -> Result<Self> {
        Ok(Self {
            material,
            eps_f: f64::INFINITY,
        })
    }
    fn eps0(&self) -> f64 {
        self.material.tensile_strength / self.material.young_modulus
    }
}

impl DamageLaw for LinearSoftening {
    const ACTIVE: bool = true;
    fn name(&self) -> &'static str {
        "linear softening (Rankine)"
    }
    fn with_band_width(mut self, h: f64) -> Result<Self> {
        self.eps_f = 2.0 * self.material.fracture_energy / (self.material.tensile_strength * h);
        assert!(self.eps_f > self.eps0(), "snap-back: the band is too wide");
        Ok(self)
    }
    fn equivalent_strain(&self, e: &SymTensor2) -> f64 {
        let c = 0.5 * (e.xx + e.yy);
        let r = (0.25 * (e.xx - e.yy).powi(2) + e.xy * e.xy).sqrt();
        (c + r).max(e.zz).max(0.0)
    }
    fn damage(&self, kappa: f64) -> f64 {
        let e0 = self.eps0();
        if kappa <= e0 {
            return 0.0;
        }
        let d = self.eps_f * (kappa - e0) / (kappa * (self.eps_f - e0));
        d.min(D_MAX)
    }
    fn threshold(&self) -> f64 {
        self.eps0()
    }
}

/// Neighbours by sorting along x and sweeping: every pair closer than the
/// radius, each row ascending.
#[derive(Debug, Default)]
struct SortAndSweep;

impl NeighbourSearch for SortAndSweep {
    fn search(&mut self, x: &[DVec2], radius: f64, list: &mut NeighbourList) -> Result<()> {
        let mut order: Vec<usize> = (0..x.len()).collect();
        order.sort_by(|&a, &b| x[a].x.total_cmp(&x[b].x));
        let mut rows: Vec<Vec<u32>> = vec![Vec::new(); x.len()];
        for (k, &i) in order.iter().enumerate() {
            for &j in &order[k + 1..] {
                if x[j].x - x[i].x >= radius {
                    break;
                }
                if (x[i] - x[j]).length_squared() < radius * radius {
                    rows[i].push(j as u32);
                    rows[j].push(i as u32);
                }
            }
        }
        list.offsets.clear();
        list.indices.clear();
        list.offsets.push(0);
        for mut row in rows {
            row.sort_unstable();
            list.indices.extend(row);
            list.offsets.push(list.indices.len());
        }
        Ok(())
    }
}

/// Symplectic (semi-implicit) Euler: `v += dt a(x)`, then `x += dt v`, the
/// internal state advanced with the rates at the new state. First order,
/// symplectic, stable for `ω Δt ≤ 2` like leapfrog.
#[derive(Debug, Clone, Default)]
struct SymplecticEuler;

impl TimeIntegrator for SymplecticEuler {
    fn name(&self) -> &'static str {
        "symplectic Euler"
    }
    fn evaluations_per_step(&self) -> u32 {
        1
    }
    fn step<F: sph_fracture::formulation::Formulation>(
        &mut self,
        sys: &mut System<F>,
        dt: f64,
    ) -> Result<()> {
        let t0 = sys.time();
        if !sys.accelerations_are_current() {
            sys.evaluate_rates()?;
            sys.evaluate_forces(t0);
        }
        sys.kick_velocities(dt, t0 + dt);
        sys.drift_positions(dt, t0 + dt);
        sys.evaluate_rates()?;
        sys.advance_internal_state(dt);
        sys.evaluate_forces(t0 + dt);
        sys.set_time(t0 + dt);
        Ok(())
    }
}

/// Pseudo-springs written from their definition, serially: one bond per
/// reference pair, `f_ij = 1 - D_ij` with `D_ij` from the two particles'
/// damage by the rule, broken for good at the critical damage.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct MySprings {
    list: NeighbourList,
    length: Vec<f64>,
    factor: Vec<f64>,
    broken: Vec<bool>,
    rule: BondDamageRule,
    critical: f64,
}

impl BondStore for MySprings {
    fn from_pairs(
        list: &NeighbourList,
        x0: &[DVec2],
        rule: BondDamageRule,
        critical: f64,
    ) -> Result<Self> {
        let mut length = Vec::with_capacity(list.pair_count());
        for i in 0..list.len() {
            for &j in list.neighbours(i) {
                length.push((x0[i] - x0[j as usize]).length());
            }
        }
        let n = length.len();
        Ok(Self {
            list: list.clone(),
            length,
            factor: vec![1.0; n],
            broken: vec![false; n],
            rule,
            critical,
        })
    }

    fn bonds(&self) -> &NeighbourList {
        &self.list
    }

    fn factors(&self) -> &[f64] {
        &self.factor
    }

    fn is_broken(&self, c: usize) -> bool {
        self.broken[c]
    }

    fn reference_length(&self, c: usize) -> f64 {
        self.length[c]
    }

    fn cut(&mut self, x0: &[DVec2], a: DVec2, b: DVec2) -> usize {
        // Strictly crossing segments: the pair's and the cut's ends lie on
        // opposite sides of each other's line.
        let crosses = |p: DVec2, q: DVec2| {
            let side = |u: DVec2, v: DVec2, w: DVec2| (v - u).perp_dot(w - u);
            side(p, q, a) * side(p, q, b) < 0.0 && side(a, b, p) * side(a, b, q) < 0.0
        };
        let mut n = 0;
        for i in 0..self.list.len() {
            for c in self.list.offsets[i]..self.list.offsets[i + 1] {
                let j = self.list.indices[c] as usize;
                if !self.broken[c] && crosses(x0[i], x0[j]) {
                    self.broken[c] = true;
                    self.factor[c] = 0.0;
                    n += 1;
                }
            }
        }
        n
    }

    fn update_rows(
        &mut self,
        damage: &[f64],
        _changed: Option<&[bool]>,
        touched: &mut [bool],
    ) -> usize {
        let mut broke = 0;
        for i in 0..self.list.len() {
            touched[i] = false;
            for c in self.list.offsets[i]..self.list.offsets[i + 1] {
                if self.broken[c] {
                    continue;
                }
                let j = self.list.indices[c] as usize;
                let d = match self.rule {
                    BondDamageRule::Mean => 0.5 * (damage[i] + damage[j]),
                    // This store reads no stretch: `Tensile` acts as `Max`.
                    BondDamageRule::Max | BondDamageRule::Tensile { .. } => {
                        damage[i].max(damage[j])
                    }
                };
                let f = if d >= self.critical {
                    self.broken[c] = true;
                    broke += 1;
                    0.0
                } else {
                    1.0 - d
                };
                if f != self.factor[c] {
                    self.factor[c] = f;
                    touched[i] = true;
                }
            }
        }
        broke
    }

    fn broken_fraction(&self) -> f64 {
        self.broken.iter().filter(|&&b| b).count() as f64 / self.broken.len().max(1) as f64
    }
}

// ---------------------------------------------------------------- the plate

const ROWS: usize = 6;
const H_RATIO: f64 = 1.3;

/// The plate's first period (s) with the given parts, over 1.3 continuum
/// periods at half the predicted stable step.
fn plate_period<K, N, C, Fs, I>(kernel: K, search: N, material: C, spec: Fs, integrator: I) -> f64
where
    K: Kernel,
    N: NeighbourSearch + 'static,
    C: Constitutive,
    Fs: FormulationSpec,
    I: TimeIntegrator,
{
    let plate = OscillatingPlate::gray(ROWS, PlateLattice::CellCentred);
    let (particles, tip) = plate.particles().unwrap();
    let mut sim = SimulationBuilder::new()
        .particles(particles)
        .spacing(plate.dx())
        .kernel(kernel)
        .neighbour_search(search)
        .material(material)
        .formulation(spec)
        .integrator(integrator)
        .time_step(TimeStep::StableFraction(0.5))
        .build()
        .unwrap();
    let y0 = sim.particles().position[tip].y;
    let (mut t, mut y) = (vec![0.0], vec![0.0]);
    sim.run_until(2.0 * OscillatingPlate::CONTINUUM_PERIOD, 1, |s| {
        t.push(s.time());
        y.push(s.particles().position[tip].y - y0);
        Ok(())
    })
    .unwrap();
    period_from_crossings(&t, &y, true).expect("the plate swings through a whole period")
}

fn plate_material() -> ElasticMaterial {
    OscillatingPlate::gray(ROWS, PlateLattice::CellCentred).material
}

fn builtin_period_tl() -> f64 {
    let h = H_RATIO * OscillatingPlate::gray(ROWS, PlateLattice::CellCentred).dx();
    plate_period(
        WendlandC2::new(h, Dimension::Two).unwrap(),
        CellGrid::new(),
        LinearElastic::plane_strain(plate_material()).unwrap(),
        TotalLagrangian::st_venant_kirchhoff(),
        Leapfrog,
    )
}

fn relative(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

#[test]
fn a_users_kernel_gives_the_builtin_period() {
    let h = H_RATIO * OscillatingPlate::gray(ROWS, PlateLattice::CellCentred).dx();
    let mine = plate_period(
        MyWendland { h },
        CellGrid::new(),
        LinearElastic::plane_strain(plate_material()).unwrap(),
        TotalLagrangian::st_venant_kirchhoff(),
        Leapfrog,
    );
    let builtin = builtin_period_tl();
    assert!(relative(mine, builtin) < 1e-9, "{mine} vs {builtin}");
    // And the physics: six rows through the thickness are coarse, and the
    // period lies 13 % above the continuum's (measured 0.2893 s against
    // 0.2552 s); a kernel of the wrong shape or width would not.
    assert!(
        relative(mine, OscillatingPlate::CONTINUUM_PERIOD) < 0.15,
        "{mine} s"
    );
    // A different kernel is a different discretisation: the cubic spline
    // gives another period, also near the continuum (measured 0.2938 s,
    // +15 %, against the Wendland kernel's 13 %).
    let cubic = plate_period(
        CubicSpline::new(h, Dimension::Two).unwrap(),
        CellGrid::new(),
        LinearElastic::plane_strain(plate_material()).unwrap(),
        TotalLagrangian::st_venant_kirchhoff(),
        Leapfrog,
    );
    println!("six-row plate period: Wendland (user's) {mine:.4} s, cubic spline {cubic:.4} s, continuum 0.2552 s");
    assert!(relative(cubic, mine) > 1e-6);
    assert!(
        relative(cubic, OscillatingPlate::CONTINUUM_PERIOD) < 0.2,
        "{cubic} s"
    );
}

#[test]
fn a_users_constitutive_model_gives_the_builtin_period() {
    let h = H_RATIO * OscillatingPlate::gray(ROWS, PlateLattice::CellCentred).dx();
    let mine = plate_period(
        WendlandC2::new(h, Dimension::Two).unwrap(),
        CellGrid::new(),
        MyHooke::new(plate_material()),
        TotalLagrangian::st_venant_kirchhoff(),
        Leapfrog,
    );
    let builtin = builtin_period_tl();
    assert!(relative(mine, builtin) < 1e-9, "{mine} vs {builtin}");
}

#[test]
fn a_users_neighbour_search_gives_the_builtin_period_to_the_bit() {
    let h = H_RATIO * OscillatingPlate::gray(ROWS, PlateLattice::CellCentred).dx();
    let mine = plate_period(
        WendlandC2::new(h, Dimension::Two).unwrap(),
        SortAndSweep,
        LinearElastic::plane_strain(plate_material()).unwrap(),
        TotalLagrangian::st_venant_kirchhoff(),
        Leapfrog,
    );
    // The same pairs in the same order: the same run.
    assert_eq!(mine, builtin_period_tl());
}

#[test]
fn a_users_time_integrator_gives_the_leapfrog_period() {
    let h = H_RATIO * OscillatingPlate::gray(ROWS, PlateLattice::CellCentred).dx();
    let mine = plate_period(
        WendlandC2::new(h, Dimension::Two).unwrap(),
        CellGrid::new(),
        LinearElastic::plane_strain(plate_material()).unwrap(),
        TotalLagrangian::st_venant_kirchhoff(),
        SymplecticEuler,
    );
    let builtin = builtin_period_tl();
    // The first mode is resolved by thousands of steps a period: the two
    // schemes differ by far less than the discretisation error.
    assert!(relative(mine, builtin) < 1e-3, "{mine} vs {builtin}");
    assert!(mine != builtin, "the user's integrator really ran");
}

#[test]
fn a_users_equation_of_state_sets_the_updated_lagrangian_pressure() {
    let m = plate_material();
    let h = H_RATIO * OscillatingPlate::gray(ROWS, PlateLattice::CellCentred).dx();
    let kernel = CubicSpline::new(h, Dimension::Two).unwrap();
    let material = LinearElastic::plane_strain(m).unwrap();
    let c = (m.bulk_modulus() / m.density).sqrt();
    let gray = UpdatedLagrangian::gray();
    assert_eq!(gray.stress, UlStress::EosDeviator);
    let builtin = plate_period(kernel, CellGrid::new(), material, gray.clone(), Leapfrog);
    let explicit = gray
        .clone()
        .with_equation_of_state(LinearEos::from_bulk_modulus(m.bulk_modulus(), m.density).unwrap());
    assert_eq!(
        plate_period(kernel, CellGrid::new(), material, explicit, Leapfrog),
        builtin
    );
    let mine = gray
        .clone()
        .with_equation_of_state(MyEos { c, rho0: m.density });
    let period = plate_period(kernel, CellGrid::new(), material, mine, Leapfrog);
    assert!(relative(period, builtin) < 1e-9, "{period} vs {builtin}");
    // A stiffer equation of state (twice the bulk modulus) stiffens the
    // plate: the pressure really comes from it.
    let stiff = gray.with_equation_of_state(MyEos {
        c: c * 2f64.sqrt(),
        rho0: m.density,
    });
    let stiffer = plate_period(kernel, CellGrid::new(), material, stiff, Leapfrog);
    assert!(stiffer < builtin * 0.99, "{stiffer} vs {builtin}");
}

#[test]
fn an_equation_of_state_of_another_density_is_refused() {
    let m = plate_material();
    let plate = OscillatingPlate::gray(ROWS, PlateLattice::CellCentred);
    let (particles, _) = plate.particles().unwrap();
    let spec = UpdatedLagrangian::gray().with_equation_of_state(MyEos {
        c: 50.0,
        rho0: 2.0 * m.density,
    });
    let err = SimulationBuilder::new()
        .particles(particles)
        .spacing(plate.dx())
        .kernel(CubicSpline::new(H_RATIO * plate.dx(), Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(m).unwrap())
        .formulation(spec)
        .build()
        .unwrap_err();
    assert!(err.to_string().contains("reference density"), "{err}");
}

// ---------------------------------------------------------------- damage

#[test]
fn a_users_damage_law_dissipates_the_fracture_energy() {
    // The crack-band bar: a regularised law dissipates G_f per unit area,
    // whatever the band width (less the trace of stiffness at D_MAX).
    let m = FractureMaterial::koyna_concrete();
    for n in [20, 40, 80] {
        let bar = pull_bar(m, LinearSoftening::new, n, 10.0, None).unwrap();
        assert!((bar.ratio - 1.0).abs() < 0.01, "N = {n}: {}", bar.ratio);
    }
}

/// The notched plate (cubic spline at `h = 0.9 dx`, cell grid, plane
/// strain, the notch pre-cut) with `spec` and damage `law`, its top pulled
/// at the scene's speed.
fn pulled_notched_plate<Fs: FormulationSpec, L: DamageLaw>(
    scene: &NotchedPlate,
    spec: Fs,
    law: L,
) -> SimulationBuilder<CubicSpline, CellGrid, LinearElastic, Fs, Leapfrog, L> {
    let (a, b) = scene.notch();
    SimulationBuilder::new()
        .particles(scene.particles().unwrap())
        .spacing(scene.dx)
        .kernel(CubicSpline::new(0.9 * scene.dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(scene.material.elastic(scene.density)).unwrap())
        .formulation(spec)
        .damage(law)
        .pre_crack(a, b)
        .prescribed_motion(sph_fracture::loads::ConstantVelocity {
            velocity: DVec2::new(0.0, scene.pull_speed),
        })
}

/// Notch-tip damage and the largest damage far from the notch's line after
/// pulling the notched plate for 8 ms with `law`.
fn notched_plate_damage<L: DamageLaw>(scene: &NotchedPlate, law: L) -> (f64, f64) {
    let b = scene.notch().1;
    let mut sim = pulled_notched_plate(scene, TotalLagrangian::st_venant_kirchhoff(), law)
        .build()
        .unwrap();
    sim.run_until(0.008, 1000, |_| Ok(())).unwrap();
    let d = &sim.formulation().damage().unwrap().damage;
    let x = &sim.particles().position;
    // Damage at the notch tip, and the largest far from the notch's
    // line (the crack runs along it).
    let tip = (0..x.len())
        .min_by(|&i, &j| (x[i] - b).length().total_cmp(&(x[j] - b).length()))
        .unwrap();
    let off_line = (0..x.len())
        .filter(|&i| (x[i].y - b.y).abs() > 0.25 * scene.size)
        .map(|i| d[i])
        .fold(0.0, f64::max);
    (d[tip], off_line)
}

#[test]
fn a_users_damage_law_cracks_the_notched_plate_from_its_notch() {
    let scene = NotchedPlate::concrete(21);
    let law = LinearSoftening::new(scene.material)
        .unwrap()
        .with_band_width(0.9 * scene.dx)
        .unwrap();
    let (tip, off) = notched_plate_damage(&scene, law);
    assert!(tip > 0.9, "notch tip damage {tip}");
    assert!(off < 0.5, "damage {off} far from the crack line");
    // The built-in law cracks the same scene: the user's law is a peer.
    let (tip_k, _) = notched_plate_damage(
        &scene,
        Kurumatani::new(scene.material)
            .unwrap()
            .with_band_width(0.9 * scene.dx)
            .unwrap(),
    );
    assert!(tip_k > 0.9);
}

/// Damage, positions and broken fraction of the notched plate pulled for
/// 6 ms with the total-Lagrangian `spec` and bond `rule`.
fn cracked_with<BS: BondStore>(
    scene: &NotchedPlate,
    rule: BondDamageRule,
    spec: TotalLagrangian<BS>,
) -> (Vec<f64>, Vec<DVec2>, f64) {
    let mut sim = pulled_notched_plate(scene, spec, Kurumatani::new(scene.material).unwrap())
        .bonds(rule, D_MAX)
        .build()
        .unwrap();
    sim.run_until(0.006, 1000, |_| Ok(())).unwrap();
    let d = sim.formulation().damage().unwrap().damage.clone();
    let broken = sim.formulation().bonds().unwrap().broken_fraction();
    (d, sim.particles().position.clone(), broken)
}

#[test]
fn a_users_bond_store_cracks_the_notched_plate_as_the_builtin_one() {
    // The same rule written by a user: the same crack, to the bit, for
    // both bond rules; the solver's bonds are of the user's type.
    let scene = NotchedPlate::concrete(21);
    for rule in [BondDamageRule::Max, BondDamageRule::Mean] {
        let builtin = cracked_with(&scene, rule, TotalLagrangian::st_venant_kirchhoff());
        let spec = TotalLagrangian::st_venant_kirchhoff().with_bond_store::<MySprings>();
        let mine = cracked_with(&scene, rule, spec);
        assert!(builtin.0.iter().any(|&d| d > 0.9), "{rule:?}: no crack");
        assert!(builtin.2 > 0.0, "{rule:?}: no broken bond");
        assert_eq!(builtin.0, mine.0, "{rule:?}: damage differs");
        assert_eq!(builtin.1, mine.1, "{rule:?}: positions differ");
        assert_eq!(builtin.2, mine.2, "{rule:?}: broken fraction differs");
    }
    // The type says which store the solver holds.
    let spec = UpdatedLagrangian::seed().with_bond_store::<MySprings>();
    let sim = pulled_notched_plate(&scene, spec, Kurumatani::new(scene.material).unwrap())
        .build()
        .unwrap();
    let bonds: &MySprings = sim.formulation().bonds().unwrap();
    assert!(bonds.broken_fraction() > 0.0, "the pre-cut notch");
}
