//! Unit tests of the updated-Lagrangian solver: lanes against pair-by-pair
//! sums, the support rows, the Verlet refresh, malformed input.

use super::super::test_block::{concrete_block, concrete_parts};
use super::*;
use crate::damage::{FractureMaterial, Kurumatani, NoDamage};
use crate::kernel::CubicSpline;
use crate::material::LinearElastic;
use crate::neighbour::CellGrid;

/// Row `i`'s acceleration pair by pair in glam, as an independent
/// reference for the lane passes: four partial sums, pair `k` of the row
/// into sum `k mod 4`, each term from `viscous_and_artificial` with fused
/// multiply–adds, then the crack closure.
fn reference_force<D: DamageLaw>(
    s: &UpdatedLagrangianSolver<CubicSpline, LinearElastic, CellGrid, D>,
    p: &Particles,
    i: usize,
) -> DVec2 {
    let mut sums = [DVec2::ZERO; 4];
    for (k, c) in s.row(i).enumerate() {
        let j = s.neighbours.indices[c] as usize;
        let g = s.pair_grad[c];
        let force = dot_vec::<true>(&s.stress_total[i], g) + dot_vec::<true>(&s.stress_total[j], g);
        let (_, t) = s.viscous_and_artificial::<true>(p, (i, j, c), force);
        let mw = p.mass[j] * s.weight(c);
        let sum = &mut sums[k % 4];
        *sum = DVec2::new(t.x.mul_add(mw, sum.x), t.y.mul_add(mw, sum.y));
    }
    let a = (sums[0] + sums[1]) + (sums[2] + sums[3]);
    match &s.springs {
        Some(springs) => {
            let m = s.material.p_wave_modulus();
            a + closure_acceleration(springs, i, &p.position, p.mass[i], m, s.dx)
        }
        None => a,
    }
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
fn check_lanes<D: DamageLaw>(
    (mut s, p, acc): (
        UpdatedLagrangianSolver<CubicSpline, LinearElastic, CellGrid, D>,
        Particles,
        Vec<DVec2>,
    ),
) {
    assert!(s.force_in_lanes() && s.lanes_fit(&p));
    assert!((0..p.len()).any(|i| s.row(i).len() % 4 != 0));
    assert!(acc.iter().any(|a| a.length() > 0.0));
    let bits = |v: DVec2| v.to_array().map(f64::to_bits);
    for (i, a) in acc.iter().enumerate() {
        assert_eq!(bits(*a), bits(reference_force(&s, &p, i)), "particle {i}");
    }
    s.compute_rates(&p).unwrap();
    assert!(s.grad_v.iter().any(|g| g.x_axis.x != 0.0));
    let m = |m: DMat2| m.to_cols_array().map(f64::to_bits);
    for i in 0..p.len() {
        // Pair by pair into four partial sums, as the force above.
        let mut sums = [RateSums::default(); 4];
        let row = s.row_pairs(i);
        for k in 0..row.idx.len() {
            s.add_rate_term::<true>(&p, i, &row, k, &mut sums[k % 4]);
        }
        let [a, b, c, e] = sums;
        let g = (a.grad + b.grad) + (c.grad + e.grad);
        let d = (a.drho + b.drho) + (c.drho + e.drho);
        let x = (a.xsph + b.xsph) + (c.xsph + e.xsph);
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
    check_lanes(evaluated(build, cubed, NoDamage, vec![]));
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
