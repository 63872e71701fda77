//! Unit tests of the updated-Lagrangian solver: lanes against pair-by-pair
//! sums, the support rows, the Verlet refresh, malformed input.

use super::super::test_block::{concrete_block, concrete_parts};
use super::*;
use crate::damage::{FractureMaterial, Kurumatani, NoDamage};
use crate::kernel::CubicSpline;
use crate::material::LinearElastic;
use crate::neighbour::CellGrid;

/// `A · v` of a symmetric tensor with each entry's second product fused
/// onto its first, as the lane passes compute it.
fn dot_fused(a: &SymTensor2, v: DVec2) -> DVec2 {
    DVec2::new(a.xy.mul_add(v.y, a.xx * v.x), a.yy.mul_add(v.y, a.xy * v.x))
}

/// `Lᵀ g`, each entry's second product fused onto its first.
fn transpose_times_fused(l: DMat2, g: DVec2) -> DVec2 {
    DVec2::new(
        l.x_axis.y.mul_add(g.y, l.x_axis.x * g.x),
        l.y_axis.y.mul_add(g.y, l.y_axis.x * g.x),
    )
}

/// The solver the lane tests evaluate.
type Solver<D> = UpdatedLagrangianSolver<CubicSpline, LinearElastic, CellGrid, D>;

/// Row `i`'s acceleration and energy rate pair by pair in glam, as an
/// independent reference for the lane passes: the momentum equation (with
/// kernel correction where on), viscosity, artificial stress and the
/// energy equation written out term by term with fused multiply–adds,
/// four partial sums, pair `k` of the row into sum `k mod 4`, then the
/// crack closure.
fn reference_force<D: DamageLaw>(s: &Solver<D>, p: &Particles, i: usize) -> (DVec2, f64) {
    let mut sums = [(DVec2::ZERO, 0.0); 4];
    let (si, li) = (s.stress_total[i], s.correction[i]);
    for (k, c) in s.row(i).enumerate() {
        let j = s.neighbours.indices[c] as usize;
        let (g, sj) = (s.pair_grad[c], s.stress_total[j]);
        let (gi, gj) = if s.opts.kernel_correction {
            (
                transpose_times_fused(li, g),
                transpose_times_fused(s.correction[j], g),
            )
        } else {
            (g, g)
        };
        let force = dot_fused(&si, gi) + dot_fused(&sj, gj);
        let (v_ij, x_ij) = (p.velocity[i] - p.velocity[j], p.position[i] - p.position[j]);
        let rho_bar = 0.5 * (p.density[i] + p.density[j]);
        let pi = s
            .opts
            .viscosity
            .map_or(0.0, |av| av.pi_fused(v_ij, x_ij, s.h, s.c0, rho_bar));
        let mut t = DVec2::new((-g.x).mul_add(pi, force.x), (-g.y).mul_add(pi, force.y));
        if let Some(asr) = s.opts.artificial_stress {
            let f = asr.pair_factor(s.pair_w[c], s.inv_w_dx);
            let r = dot_fused(&(s.art[i] + s.art[j]), g);
            t = DVec2::new(r.x.mul_add(f, t.x), r.y.mul_add(f, t.y));
        }
        let mw = p.mass[j] * s.weight(c);
        let (a, e) = &mut sums[k % 4];
        *a = DVec2::new(t.x.mul_add(mw, a.x), t.y.mul_add(mw, a.y));
        if s.opts.energy_equation {
            let (txy, pxx, pyy) = (si.xy + sj.xy, si.xx + sj.xx - pi, si.yy + sj.yy - pi);
            let tv = DVec2::new(txy.mul_add(g.y, pxx * g.x), pyy.mul_add(g.y, txy * g.x));
            let dot = v_ij.y.mul_add(tv.y, v_ij.x * tv.x);
            *e = (-(0.5 * mw)).mul_add(dot, *e);
        }
    }
    let a = (sums[0].0 + sums[1].0) + (sums[2].0 + sums[3].0);
    let e = (sums[0].1 + sums[1].1) + (sums[2].1 + sums[3].1);
    let a = match &s.springs {
        Some(springs) => {
            let m = s.material.p_wave_modulus();
            a + closure_acceleration(springs, i, &p.position, p.mass[i], m, s.dx)
        }
        None => a,
    };
    (a, e)
}

/// Row `i`'s velocity gradient, density rate and XSPH sum pair by pair in
/// glam, with fused multiply–adds and four partial sums, as
/// [`reference_force`].
fn reference_rates<D: DamageLaw>(s: &Solver<D>, p: &Particles, i: usize) -> (DMat2, f64, DVec2) {
    let mut sums = [(DMat2::ZERO, 0.0, DVec2::ZERO); 4];
    let row = s.row_pairs(i);
    for k in 0..row.idx.len() {
        let j = row.idx[k] as usize;
        let gw = row.grad[k];
        let v = p.velocity[j] - p.velocity[i];
        let w = s.weight(row.first + k);
        let g = if s.opts.kernel_correction {
            transpose_times_fused(s.correction[i], gw)
        } else {
            gw
        };
        let vw = s.volume[j] * w;
        let (m, d, x) = &mut sums[k % 4];
        m.x_axis = DVec2::new(
            (v.x * g.x).mul_add(vw, m.x_axis.x),
            (v.y * g.x).mul_add(vw, m.x_axis.y),
        );
        m.y_axis = DVec2::new(
            (v.x * g.y).mul_add(vw, m.y_axis.x),
            (v.y * g.y).mul_add(vw, m.y_axis.y),
        );
        let v_dot_g = v.y.mul_add(gw.y, v.x * gw.x);
        *d = (-(p.mass[j] * w)).mul_add(v_dot_g, *d);
        if s.opts.xsph.is_some() {
            let rho_bar = 0.5 * (p.density[i] + p.density[j]);
            let kw = p.mass[j] / rho_bar * row.w[k];
            *x = DVec2::new(v.x.mul_add(kw, x.x), v.y.mul_add(kw, x.y));
        }
    }
    let [a, b, c, e] = sums;
    (
        (a.0 + b.0) + (c.0 + e.0),
        (a.1 + b.1) + (c.1 + e.1),
        (a.2 + b.2) + (c.2 + e.2),
    )
}

/// A 41 × 23 concrete block, stretched, sheared and shaken smoothly,
/// its rates and stresses evaluated twice.
fn evaluated<D: DamageLaw>(
    build: lanes::Build,
    spec: UpdatedLagrangian,
    damage: D,
    pre_cracks: Vec<(DVec2, DVec2)>,
) -> (
    UpdatedLagrangianSolver<CubicSpline, LinearElastic, CellGrid, D>,
    Particles,
    Vec<DVec2>,
) {
    let dx = 0.5;
    let mut p = concrete_block(dx, DVec2::new(20.5, 11.5));
    let parts = SolverParts {
        pre_cracks,
        ..concrete_parts(dx, 1.3, CellGrid::new(), damage, 1e-4)
    };
    let mut s = spec.into_solver(parts, &p).unwrap();
    s.build = build;
    let mut acc = vec![DVec2::ZERO; p.len()];
    for step in 0..2 {
        for i in 0..p.len() {
            let x = p.position[i];
            p.velocity[i] = DVec2::new(
                0.3 * (x.y * 0.7 + step as f64).sin(),
                0.2 * (x.x * 0.3).cos(),
            );
            p.position[i] += p.velocity[i] * 1e-4 + DVec2::new(1e-4 * x.x, 0.0);
        }
        s.compute_rates(&p).unwrap();
        s.advance(1e-4, &mut p);
        s.accelerations(&p, &mut acc);
    }
    (s, p, acc)
}

/// The force and rates passes (four-lane groups where the processor
/// has AVX2) are bit for bit their partial sums taken pair by pair.
fn check_lanes<D: DamageLaw>((mut s, p, acc): (Solver<D>, Particles, Vec<DVec2>)) {
    assert!(s.lanes_fit(&p));
    assert!((0..p.len()).any(|i| s.row(i).len() % 4 != 0));
    assert!(acc.iter().any(|a| a.length() > 0.0));
    let bits = |v: DVec2| v.to_array().map(f64::to_bits);
    for (i, a) in acc.iter().enumerate() {
        let (a_ref, e_ref) = reference_force(&s, &p, i);
        assert_eq!(bits(*a), bits(a_ref), "particle {i}");
        if s.opts.energy_equation {
            assert_eq!(
                s.energy_rate[i].to_bits(),
                e_ref.to_bits(),
                "energy rate {i}"
            );
        }
    }
    if s.opts.energy_equation {
        assert!(s.energy_rate.iter().any(|e| *e != 0.0));
    }
    s.compute_rates(&p).unwrap();
    assert!(s.grad_v.iter().any(|g| g.x_axis.x != 0.0));
    let m = |m: DMat2| m.to_cols_array().map(f64::to_bits);
    for i in 0..p.len() {
        let (g, d, x) = reference_rates(&s, &p, i);
        assert_eq!(m(s.grad_v[i]), m(g), "velocity gradient of particle {i}");
        assert_eq!(s.density_rate[i].to_bits(), d.to_bits(), "density rate {i}");
        if let Some(eps) = s.opts.xsph {
            assert_eq!(bits(s.xsph[i]), bits(x * eps), "XSPH of particle {i}");
        }
    }
}

#[test]
fn lane_passes_are_bitwise_the_pair_by_pair_sums() {
    // Every build of the lane passes (where the processor has it).
    for build in lanes::Build::every() {
        lane_passes_in(build);
    }
}

fn lane_passes_in(build: lanes::Build) {
    // Equation of state, viscosity, artificial stress, XSPH; Verlet list.
    let gray = UpdatedLagrangian::gray();
    let (s, p, acc) = evaluated(build, gray.clone(), NoDamage, vec![]);
    assert!(s.springs.is_none() && s.art.iter().any(|r| *r != SymTensor2::ZERO));
    check_lanes((s, p, acc));
    // An artificial-stress exponent other than 4.
    let mut cubed = gray;
    cubed.artificial_stress = Some(ArtificialStress {
        epsilon: 0.3,
        exponent: 3,
    });
    check_lanes(evaluated(build, cubed.clone(), NoDamage, vec![]));
    // Kernel correction and the energy equation.
    let mut corrected = cubed.with_kernel_correction();
    corrected.energy_equation = true;
    let (s, p, acc) = evaluated(build, corrected, NoDamage, vec![]);
    assert!(s
        .correction
        .iter()
        .any(|l| !l.abs_diff_eq(DMat2::IDENTITY, 1e-3)));
    check_lanes((s, p, acc));
    // Total strain with damage and a pre-cut crack: bond factors below 1.
    let concrete = FractureMaterial::koyna_concrete();
    let law = Kurumatani::new(concrete)
        .unwrap()
        .with_band_width(0.5)
        .unwrap();
    let crack = vec![(DVec2::new(5.1, 6.1), DVec2::new(12.3, 6.3))];
    let (s, p, acc) = evaluated(build, UpdatedLagrangian::seed(), law, crack);
    let springs = s.springs.as_ref().unwrap();
    assert!((0..s.neighbours.pair_count()).any(|c| springs.factor(c) < 1.0));
    check_lanes((s, p, acc));
}

/// A cell-grid search that counts its calls.
#[derive(Debug, Default)]
struct Counted {
    grid: CellGrid,
    calls: usize,
}

impl NeighbourSearch for Counted {
    fn search(&mut self, x: &[DVec2], radius: f64, list: &mut NeighbourList) -> Result<()> {
        self.calls += 1;
        self.grid.search(x, radius, list)
    }
}

/// Whether every row of `s` holds, in ascending order, exactly the
/// particles inside the kernel support at the positions `p`, as a
/// brute-force search finds them.
fn rows_are_the_support(
    s: &UpdatedLagrangianSolver<CubicSpline, LinearElastic, Counted, NoDamage>,
    p: &Particles,
) -> bool {
    let mut exact = NeighbourList::default();
    crate::neighbour::BruteForce
        .search(&p.position, s.kernel.support_radius(), &mut exact)
        .unwrap();
    (0..p.len()).all(|i| s.neighbours.indices[s.row(i)] == *exact.neighbours(i))
}

#[test]
fn the_verlet_list_is_searched_again_only_once_two_particles_may_have_closed_the_skin() {
    let dx = 0.5;
    let mut p = concrete_block(dx, DVec2::new(10.5, 6.0));
    let parts = concrete_parts(dx, 1.3, Counted::default(), NoDamage, 0.0);
    let spec = UpdatedLagrangian::gray();
    let mut s = spec.clone().into_solver(parts, &p).unwrap();
    // Support 1.3 m, skin 0.26 m, searched within 1.56 m.
    let skin = spec.neighbour_skin * s.kernel.support_radius();
    assert!((skin - 0.26).abs() < 1e-12);
    s.compute_rates(&p).unwrap();
    assert_eq!(s.search.calls, 1);
    let rows = |s: &UpdatedLagrangianSolver<_, _, _, _>| -> Vec<Vec<u32>> {
        (0..s.row_end.len())
            .map(|i| s.neighbours.indices[s.row(i)].to_vec())
            .collect()
    };
    let before = rows(&s);
    let at_search = p.position.clone();
    // The whole body carried far past the skin, and the particles then
    // jostled within a box 0.25 m by 0.05 m (diagonal 0.255 m): pairs
    // 1.5 m apart along x come inside the support, yet the list holds
    // them, so no search is needed.
    let jostle = |k: usize| {
        let h = (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
        let u = h as f64 / (1u64 << 53) as f64;
        DVec2::new(0.25 * u, 0.05 * (1.0 - u) * ((k % 7) as f64 / 6.0))
    };
    for (i, x) in p.position.iter_mut().enumerate() {
        *x = at_search[i] + DVec2::new(7.0, -3.0) + jostle(i);
    }
    s.compute_rates(&p).unwrap();
    assert_eq!(s.search.calls, 1);
    assert!(rows_are_the_support(&s, &p));
    assert_ne!(rows(&s), before, "the jostle should change some rows");
    // A box whose diagonal reaches the skin: searched again.
    p.position[3].x += 0.26;
    s.compute_rates(&p).unwrap();
    assert_eq!(s.search.calls, 2);
    assert!(rows_are_the_support(&s, &p));
}

/// A cell-grid search whose answers after the first give every particle
/// the next one as its neighbour, the last one an index past the end.
#[derive(Debug, Default)]
struct BrokenAfterFirst(Counted);

impl NeighbourSearch for BrokenAfterFirst {
    fn search(&mut self, x: &[DVec2], radius: f64, list: &mut NeighbourList) -> Result<()> {
        if self.0.calls == 0 {
            return self.0.search(x, radius, list);
        }
        list.offsets = (0..=x.len()).collect();
        list.indices = (1..=x.len() as u32).collect();
        Ok(())
    }
}

#[test]
fn a_malformed_list_from_a_later_search_is_an_error_not_a_panic() {
    let (_, mut p, _) = evaluated(
        lanes::Build::detect(),
        UpdatedLagrangian::gray(),
        NoDamage,
        vec![],
    );
    let parts = concrete_parts(0.5, 1.3, BrokenAfterFirst::default(), NoDamage, 0.0);
    let mut s = UpdatedLagrangian::gray().into_solver(parts, &p).unwrap();
    s.compute_rates(&p).unwrap();
    // Past the skin: the next evaluation searches again.
    p.position[7].x += 0.5;
    let r = s.compute_rates(&p);
    assert!(matches!(r, Err(Error::IncompatibleParts(_))), "{r:?}");
}

#[test]
fn the_spectral_split_keeps_a_damaged_particles_compression_and_no_tension() {
    let dx = 0.5;
    let p = concrete_block(dx, DVec2::new(10.5, 5.5));
    let law = Kurumatani::new(FractureMaterial::koyna_concrete())
        .unwrap()
        .with_band_width(dx)
        .unwrap();
    for split in [StressSplit::Isotropic, StressSplit::Spectral] {
        for strain in [-1e-4, 1e-4] {
            let parts = SolverParts {
                stress_split: split,
                ..concrete_parts(dx, 1.3, CellGrid::new(), law, 0.0)
            };
            let mut s = UpdatedLagrangian::seed().into_solver(parts, &p).unwrap();
            // Damage 1 everywhere, with a history no strain here raises,
            // and a uniaxial total strain along x.
            s.history.damage.fill(1.0);
            s.history.kappa.fill(1.0);
            let e = SymTensor2::new(strain, 0.0, 0.0, 0.0);
            s.state.fill(e);
            let mut acc = vec![DVec2::ZERO; p.len()];
            s.compute_rates(&p).unwrap();
            s.accelerations(&p, &mut acc);
            let intact = s.material.stress(&e);
            // Isotropic: the stress stays whole (the bonds carry the
            // damage); spectral: compression whole, tension gone.
            let want = match (split, strain < 0.0) {
                (StressSplit::Spectral, false) => SymTensor2::ZERO,
                _ => intact,
            };
            let tol = 1e-6 * intact.xx.abs();
            for (i, sigma) in s.stress().iter().enumerate() {
                let d = [sigma.xx - want.xx, sigma.yy - want.yy, sigma.xy - want.xy];
                assert!(
                    d.iter().all(|d| d.abs() < tol),
                    "{split:?} strain {strain}: particle {i} has {sigma:?}, want {want:?}"
                );
            }
        }
    }
}

/// The correction matrix rule that docs/physics.md states: the exact
/// inverse above the floor `|det M| > 1e-6 ‖M‖²`, the identity at or
/// below it, and so an amplification up to about 10⁶ for a matrix just
/// above it (docs/crack_study.md measures what that does to the dam).
#[test]
fn the_correction_is_the_inverse_above_its_floor_and_the_identity_below() {
    // Whole support: M ≈ I, inverted exactly.
    let m = DMat2::from_cols(DVec2::new(1.02, 0.03), DVec2::new(0.03, 0.97));
    let b = invert_or_identity(m);
    assert!((m * b).abs_diff_eq(DMat2::IDENTITY, 1e-14));
    // Bonds on one line only (the x axis): singular, no correction.
    let line = DMat2::from_cols(DVec2::new(0.6, 0.0), DVec2::ZERO);
    assert_eq!(invert_or_identity(line), DMat2::IDENTITY);
    // The same with a nearly broken bond across (f = 0.001): just above
    // the floor, so the across direction is scaled by 1/0.0005.
    let weak = DMat2::from_cols(DVec2::new(0.6, 0.0), DVec2::new(0.0, 5e-4));
    assert!(weak.determinant() > 1e-6 * (0.36 + 2.5e-7));
    assert!((invert_or_identity(weak).y_axis.y - 2000.0).abs() < 1e-9);
    // Below the floor it is the identity again.
    let weaker = DMat2::from_cols(DVec2::new(0.6, 0.0), DVec2::new(0.0, 5e-7));
    assert_eq!(invert_or_identity(weaker), DMat2::IDENTITY);
    // A matrix with a non-finite entry is never inverted.
    let bad = DMat2::from_cols(DVec2::new(f64::NAN, 0.0), DVec2::new(0.0, 1.0));
    assert_eq!(invert_or_identity(bad), DMat2::IDENTITY);
}
