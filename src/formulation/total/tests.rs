//! Unit tests of the total-Lagrangian solver: every lane width against a
//! plain glam transcription of the equations, sparse updates against full
//! ones, malformed input.

use super::super::test_block::{concrete_block, concrete_parts};
use super::*;
use crate::bonds::BondDamageRule;
use crate::damage::{FractureMaterial, Kurumatani, NoDamage};
use crate::kernel::CubicSpline;
use crate::material::LinearElastic;
use crate::neighbour::CellGrid;

/// The solver's equations transcribed particle by particle with glam, as
/// an independent reference for the lane passes (with the same fused
/// multiply–adds, so that the results agree bit for bit).
impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore>
    TotalLagrangianSolver<K, C, S, D, BS>
{
    /// `F - I` and `Ḟ` of particle `i`: `Σ_j (a_j - a_i) ⊗ (V0_j f_ij
    /// B_iᵀ ∇W_ij)` of the displacements and of the velocities.
    fn reference_gradients(&self, p: &Particles, i: usize) -> (DMat2, DMat2) {
        // m += a ⊗ g entry by entry with fused multiply–adds.
        let add_outer = |m: &mut DMat2, a: DVec2, g: DVec2| {
            m.x_axis = DVec2::new(a.x.mul_add(g.x, m.x_axis.x), a.y.mul_add(g.x, m.x_axis.y));
            m.y_axis = DVec2::new(a.x.mul_add(g.y, m.y_axis.x), a.y.mul_add(g.y, m.y_axis.y));
        };
        let (mut m, mut mv) = (DMat2::ZERO, DMat2::ZERO);
        let nl = &self.neighbours;
        let ui = p.position[i] - self.reference[i];
        for k in nl.offsets[i]..nl.offsets[i + 1] {
            let j = nl.indices[k] as usize;
            let uj = p.position[j] - self.reference[j];
            add_outer(&mut m, uj - ui, self.grad_cv[k]);
            add_outer(&mut mv, p.velocity[j] - p.velocity[i], self.grad_cv[k]);
        }
        (m, mv)
    }

    /// First Piola–Kirchhoff stress for `F = f`, `Ḟ = f_dot` and damage
    /// `damage`: `S = (1 - D) C : ε + β (1 - D) C : ε̇`, `P = S` or `F S`.
    fn reference_piola(&self, f: DMat2, f_dot: DMat2, damage: f64) -> DMat2 {
        let keep = 1.0 - damage;
        let by_parts = self.split.by_parts();
        let split = |e: &SymTensor2| self.split.stress(&self.material, e, damage);
        // A damaged particle's split reads the strain whose in-plane trace
        // is the area change `det F - 1` (Green–Lagrange).
        let mut e = self.strain_of(f);
        if damage != 0.0 && matches!(self.opts.strain, StrainMeasure::GreenLagrange) {
            let shift = (f.determinant() - 1.0 - e.xx - e.yy) * 0.5;
            e = SymTensor2::new(e.xx + shift, e.yy + shift, e.xy, e.zz);
        }
        let mut s = match by_parts {
            true => split(&e).to_mat2(),
            false => (self.material.stress(&self.strain_of(f)) * keep).to_mat2(),
        };
        if self.beta > 0.0 {
            let rate = match self.opts.strain {
                StrainMeasure::Small => SymTensor2::from_mat2_sym(f_dot, 0.0),
                StrainMeasure::GreenLagrange => {
                    SymTensor2::from_mat2_sym(f_dot.transpose() * f, 0.0)
                }
            };
            s += match by_parts {
                true => (split(&rate) * self.beta).to_mat2(),
                false => self.material.stress(&rate).to_mat2() * (self.beta * keep),
            };
        }
        match self.opts.strain {
            StrainMeasure::Small => s,
            StrainMeasure::GreenLagrange => f * s,
        }
    }

    /// The crack closure of particle `i`, `(0.5 / m_i) ρ_i Σ` of
    /// `closure_pair` over its weakened bonds.
    fn reference_closure(&self, p: &Particles, i: usize) -> DVec2 {
        let (Some(springs), true) = (&self.springs, self.damaged_row[i]) else {
            return DVec2::ZERO;
        };
        let nl = &self.neighbours;
        let mut close = DVec2::ZERO;
        for k in nl.offsets[i]..nl.offsets[i + 1] {
            let w = self.weight(k);
            if w < 1.0 {
                let x_ij = p.position[i] - p.position[nl.indices[k] as usize];
                let r0 = springs.reference_length(k);
                let m = self.p_wave_modulus;
                close += super::super::closure_pair(x_ij, w, r0, m, self.dx);
            }
        }
        close * (0.5 / p.mass[i]) * p.density[i]
    }

    /// Acceleration of particle `i` from the stress, the viscosity and the
    /// crack closure (no hourglass control or contact).
    fn reference_force(&self, p: &Particles, i: usize) -> DVec2 {
        let nl = &self.neighbours;
        let (xi, vi, rho_i) = (p.position[i], p.velocity[i], p.density[i]);
        let (mut a, mut visc) = (DVec2::ZERO, DVec2::ZERO);
        let pbi = self.piola_b.get(i);
        for k in nl.offsets[i]..nl.offsets[i + 1] {
            let j = nl.indices[k] as usize;
            let (q, g) = (pbi + self.piola_b.get(j), self.grad_v[k]);
            // a += q g: each component its y_axis term, then its x_axis
            // term, each a fused multiply–add.
            let x = q.x_axis.x.mul_add(g.x, q.y_axis.x.mul_add(g.y, a.x));
            let y = q.x_axis.y.mul_add(g.x, q.y_axis.y.mul_add(g.y, a.y));
            a = DVec2::new(x, y);
            if let Some(av) = self.opts.viscosity {
                let rho_bar = 0.5 * (rho_i + p.density[j]);
                let x_ij = xi - p.position[j];
                let pi = av.pi_fused(vi - p.velocity[j], x_ij, self.h, self.sound_speed, rho_bar);
                if pi != 0.0 {
                    let s = pi * p.density[j];
                    visc = DVec2::new(g.x.mul_add(s, visc.x), g.y.mul_add(s, visc.y));
                }
            }
        }
        a -= visc * rho_i;
        a += self.reference_closure(p, i);
        a * (1.0 / rho_i)
    }
}

/// Kurumatani damage of the Koyna concrete with a crack band `dx` (m) wide.
fn koyna_law(dx: f64) -> Kurumatani {
    Kurumatani::new(FractureMaterial::koyna_concrete())
        .unwrap()
        .with_band_width(dx)
        .unwrap()
}

/// A 41 × 23 block, moved and shaken smoothly, with a pre-crack so that
/// some rows are damaged and take the row-by-row path.
fn solver(
    ratio: f64,
    beta: f64,
) -> (
    TotalLagrangianSolver<CubicSpline, LinearElastic, CellGrid, Kurumatani>,
    Particles,
) {
    solver_with(ratio, beta, TotalLagrangian::st_venant_kirchhoff(), None)
}

/// [`solver`] with the formulation's options `spec` (viscosity added)
/// and the particles that may damage.
fn solver_with(
    ratio: f64,
    beta: f64,
    mut spec: TotalLagrangian,
    can_damage: Option<Vec<bool>>,
) -> (
    TotalLagrangianSolver<CubicSpline, LinearElastic, CellGrid, Kurumatani>,
    Particles,
) {
    let dx = 0.5;
    let mut p = concrete_block(dx, DVec2::new(20.5, 11.5));
    let law = koyna_law(dx);
    let parts = SolverParts {
        pre_cracks: vec![(DVec2::new(5.1, 6.1), DVec2::new(12.3, 6.3))],
        can_damage,
        ..concrete_parts(dx, ratio, CellGrid::new(), law, beta)
    };
    spec.viscosity = Some(ArtificialViscosity::seed());
    let s = spec.into_solver(parts, &p).unwrap();
    for i in 0..p.len() {
        let x = p.position[i];
        p.position[i] += DVec2::new(
            2e-4 * (x.y * 0.7).sin() + 5e-4 * (x.x * 0.5).sin(),
            1e-4 * (x.x * 0.3).cos(),
        );
        p.velocity[i] = DVec2::new(1e-2 * (x.x * 1.3 + x.y).sin(), 1e-2 * (x.y * 2.1).cos());
    }
    (s, p)
}

#[test]
fn set_indices_lists_the_set_flags_in_order() {
    let mut flags = vec![false; 200];
    for i in [0, 63, 64, 130, 199] {
        flags[i] = true;
    }
    let mut out = vec![7];
    set_indices(&flags, &mut out);
    assert_eq!(out, [0, 63, 64, 130, 199]);
    set_indices(&[false; 5], &mut out);
    assert!(out.is_empty());
    set_indices(&[], &mut out);
    assert!(out.is_empty());
}

#[test]
fn bond_and_correction_updates_of_the_changed_rows_match_a_full_update() {
    let (mut s, mut p) = solver(0.9, 3e-4);
    let initial = s.springs.clone().unwrap();
    let broken0 = initial.broken_fraction();
    let shift: Vec<DVec2> = (0..p.len())
        .map(|i| p.position[i] - s.reference[i])
        .collect();
    let mut acc = vec![DVec2::ZERO; p.len()];
    let (mut sparse, mut damaged) = (0, 0);
    // The motion grows from one evaluation to the next, and damage
    // with it.
    for m in 0..8 {
        for i in 0..p.len() {
            p.position[i] = s.reference[i] + shift[i] * (1.0 + 0.4 * m as f64);
        }
        s.accelerations(&p, &mut acc);
        damaged += usize::from(s.damage_changed.contains(&true));
        sparse += usize::from(!s.stale_all && !s.stale_rows.is_empty());
    }
    s.update_correction(&p);
    assert!(damaged > 3 && sparse > 3, "{damaged} {sparse}");
    // The bonds, updated row by row around the changed particles, are
    // those of a full update from the final damage (damage only grows).
    let mut full = initial;
    full.update(&s.history.damage);
    let springs = s.springs.as_ref().unwrap();
    assert!(springs.factors().iter().any(|&f| f > 0.0 && f < 1.0));
    assert!(springs.broken_fraction() > broken0);
    assert_eq!(springs, &full);
    // The corrections, recomputed for the listed rows, are those of a
    // recomputation of every row.
    let bits = |m: &[DMat2]| {
        m.iter()
            .map(|m| m.to_cols_array().map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    let vbits = |v: &[DVec2]| {
        v.iter()
            .map(|v| v.to_array().map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    type Solver = TotalLagrangianSolver<CubicSpline, LinearElastic, CellGrid, Kurumatani>;
    let state = |s: &Solver| {
        let volumes: Vec<u64> = s.pair_volume.iter().map(|v| v.to_bits()).collect();
        let pairs = (vbits(&s.grad_v), vbits(&s.grad_cv), vbits(&s.closure_pairs));
        let lanes = (
            s.grad_v_lanes.clone(),
            s.grad_cv_lanes.clone(),
            s.closure_lanes.clone(),
            s.closure_mask.clone(),
        );
        (bits(&s.b), volumes, s.damaged_row.clone(), pairs, lanes)
    };
    let before = state(&s);
    s.stale_all = true;
    s.update_correction(&p);
    let after = state(&s);
    assert!(before == after);
}

#[test]
fn lane_passes_are_bitwise_the_row_by_row_ones() {
    // Every build of the lane passes (where the processor has it).
    for build in lanes::Build::every() {
        lane_passes_in(build);
    }
}

fn lane_passes_in(build: lanes::Build) {
    let n = solver(0.9, 0.0).1.len();
    // Every third particle of the first half may damage; the blocks of
    // the second half skip the damage test.
    let some: Vec<bool> = (0..n).map(|i| i % 3 == 0 && i < n / 2).collect();
    let small = TotalLagrangian::small_strain();
    let svk = TotalLagrangian::st_venant_kirchhoff;
    let (iso, spectral) = (StressSplit::Isotropic, StressSplit::Spectral);
    for (ratio, beta, spec, can_damage, split) in [
        (0.9, 3e-4, svk(), None, iso),
        (1.3, 3e-4, svk(), None, iso),
        (0.9, 0.0, svk(), None, iso),
        (0.9, 3e-4, small.clone(), None, iso),
        (1.3, 0.0, small.clone(), Some(some), iso),
        (0.9, 3e-4, svk(), None, spectral),
        (0.9, 3e-4, small, None, spectral),
    ] {
        let (mut s, p) = solver_with(ratio, beta, spec, can_damage);
        s.build = build;
        s.split = split;
        assert!(s.lanes.blocks() > 0 && s.damaged_row.contains(&true));
        if let Some(c) = &s.block_can_damage {
            assert!(c.contains(&true) && c.contains(&false));
        }
        let before = s.history.clone();
        let mut acc = vec![DVec2::ZERO; p.len()];
        s.accelerations(&p, &mut acc);
        // Both lane passes ran, on most rows (a failed precondition
        // would fall back to the row path with the same results).
        if build.wide() {
            let [update, force] = [0, 1].map(|k| s.lane_rows[k].get());
            assert!(
                update > p.len() / 2 && force > p.len() / 4,
                "{update} {force}"
            );
        }
        // The motion damages some particles in this evaluation.
        assert!(s.damage_changed.contains(&true));
        for i in 0..p.len() {
            // The deformation pass, row by row, with the damage it left.
            let (g, mut g_dot) = s.reference_gradients(&p, i);
            if beta == 0.0 {
                g_dot = DMat2::ZERO;
            }
            let f = DMat2::IDENTITY + g;
            // The damage update, particle by particle, from the history
            // before the pass.
            let (mut k, mut d, mut w) = (before.kappa[i], before.damage[i], before.dissipated[i]);
            if s.can_damage.as_ref().is_none_or(|c| c[i]) {
                let (law, m) = (&s.law, &s.material);
                let e = s.strain_of(f);
                let split = s.split;
                crate::damage::advance_particle(
                    law,
                    m,
                    split,
                    &e,
                    (i, s.damage_dt),
                    p.volume[i],
                    &mut k,
                    &mut d,
                    &mut w,
                );
            }
            let h = &s.history;
            assert_eq!(
                [h.kappa[i], h.damage[i], h.dissipated[i]].map(f64::to_bits),
                [k, d, w].map(f64::to_bits),
                "damage of particle {i}"
            );
            let pk = s.reference_piola(f, g_dot, s.history.damage[i]);
            let bits = |m: DMat2| m.to_cols_array().map(f64::to_bits);
            assert_eq!(bits(s.f[i]), bits(f), "F of particle {i}");
            assert_eq!(
                bits(s.piola_b.get(i)),
                bits(pk * s.b[i].transpose()),
                "P of particle {i}"
            );
        }
        let rows: Vec<DVec2> = (0..p.len()).map(|i| s.reference_force(&p, i)).collect();
        assert!(rows.iter().any(|a| a.length() > 0.0));
        // The pre-crack's faces are pressed together in places (a
        // closure to compute) and pulled apart in others (slots the
        // lane pass skips).
        let closing = |i: usize| s.reference_closure(&p, i) != DVec2::ZERO;
        assert!((0..p.len()).any(closing));
        assert!((0..p.len()).any(|i| s.damaged_row[i] && !closing(i)));
        for (i, (a, b)) in acc.iter().zip(&rows).enumerate() {
            assert_eq!(
                a.to_array().map(f64::to_bits),
                b.to_array().map(f64::to_bits),
                "particle {i}"
            );
        }
    }
}

#[test]
fn cauchy_stress_on_request_follows_the_last_evaluation() {
    let (mut s, p0) = solver(0.9, 3e-4);
    let e = 5e-5; // below the damage threshold f_t / E = 1.03e-4
    let mut p = p0.clone();
    p.velocity.fill(DVec2::ZERO);
    for (x, x0) in p.position.iter_mut().zip(s.reference.iter()) {
        *x = DVec2::new((1.0 + e) * x0.x, x0.y);
    }
    let mut acc = vec![DVec2::ZERO; p.len()];
    s.accelerations(&p, &mut acc);
    assert_eq!(s.stress_is_finite(), Some(true));
    // Uniform stretch of St Venant–Kirchhoff: S = C : E, σ = F S Fᵀ / J.
    let c = FractureMaterial::koyna_concrete();
    let (ym, nu) = (c.young_modulus, c.poisson_ratio);
    let (lambda, g) = (
        ym * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
        ym / (2.0 * (1.0 + nu)),
    );
    let exx = 0.5 * ((1.0 + e) * (1.0 + e) - 1.0);
    let (sxx, syy) = ((lambda + 2.0 * g) * exx, lambda * exx);
    let i = (0..p.len())
        .min_by(|&a, &b| {
            let d = |k: usize| s.reference[k].distance(DVec2::new(16.0, 3.0));
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let sigma = s.stress()[i];
    assert!((sigma.xx - (1.0 + e) * sxx).abs() < 1e-9 * sxx, "{sigma:?}");
    assert!((sigma.yy - syy / (1.0 + e)).abs() < 1e-9 * sxx, "{sigma:?}");
    assert!(sigma.xy.abs() < 1e-9 * sxx, "{sigma:?}");
    // A second evaluation replaces the stress asked for after the first.
    let first = s.stress().to_vec();
    s.accelerations(&p0, &mut acc);
    let second = s.stress().to_vec();
    let (mut fresh, _) = solver(0.9, 3e-4);
    fresh.accelerations(&p0, &mut acc);
    assert_ne!(first, second);
    assert_eq!(second, fresh.stress());
}

/// A search that gives every particle the next one as its neighbour,
/// the last one an index past the end.
#[derive(Debug)]
struct PastTheEnd;

impl NeighbourSearch for PastTheEnd {
    fn search(&mut self, x: &[DVec2], _radius: f64, list: &mut NeighbourList) -> Result<()> {
        list.offsets = (0..=x.len()).collect();
        list.indices = (1..=x.len() as u32).collect();
        Ok(())
    }
}

#[test]
fn the_integrator_shares_the_reference_of_the_displacement_columns() {
    // So that the closing pass can fill them (it fills them only then):
    // particles at the solver's reference positions share them, moved
    // ones do not.
    for at_reference in [true, false] {
        let (s, mut p) = solver(1.0, 0.0);
        if at_reference {
            p.position = s.reference.to_vec();
        }
        let mut sys = crate::integrator::System::new(p, s, Default::default());
        if let Some(c) = sys.formulation.lend_displacement_columns() {
            assert_eq!(Arc::ptr_eq(c.reference(), &sys.reference), at_reference);
            sys.formulation.return_displacement_columns(c, false);
        } else {
            assert!(
                !sys.formulation.build.wide(),
                "the lane passes keep columns"
            );
        }
    }
}

#[test]
fn a_malformed_neighbour_list_is_an_error_not_a_panic() {
    let (_, p) = solver(0.9, 0.0);
    let parts = concrete_parts(0.5, 0.9, PastTheEnd, NoDamage, 0.0);
    let r = TotalLagrangian::st_venant_kirchhoff().into_solver(parts, &p);
    assert!(matches!(r, Err(Error::IncompatibleParts(_))), "{r:?}");
}

#[test]
fn a_fully_damaged_block_keeps_its_compression_only_with_the_spectral_split() {
    let dx = 0.5;
    let law = koyna_law(dx);
    for split in [StressSplit::Isotropic, StressSplit::Spectral] {
        for strain in [-1e-4, 1e-4] {
            let mut p = concrete_block(dx, DVec2::new(10.5, 5.5));
            let parts = SolverParts {
                stress_split: split,
                ..concrete_parts(dx, 0.9, CellGrid::new(), law, 0.0)
            };
            let mut s = TotalLagrangian::small_strain()
                .into_solver(parts, &p)
                .unwrap();
            // Damage 1 everywhere, with a history no strain here raises.
            s.history.damage.fill(1.0);
            s.history.kappa.fill(1.0);
            // Uniaxial strain along x.
            for x in &mut p.position {
                x.x *= 1.0 + strain;
            }
            let mut acc = vec![DVec2::ZERO; p.len()];
            s.compute_rates(&p).unwrap();
            s.accelerations(&p, &mut acc);
            let intact = s.material.stress(&SymTensor2::new(strain, 0.0, 0.0, 0.0));
            let want = match (split, strain < 0.0) {
                (StressSplit::Spectral, true) => intact,
                _ => SymTensor2::ZERO,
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

#[test]
fn a_sheared_damaged_block_keeps_the_pressure_of_its_area_change() {
    // Squeezed by 0.1 % along x and sheared by 10 %: the area shrinks
    // (`det F = 0.999`), but `tr E = -c + c²/2 + γ²/2` is positive, so a
    // split reading `tr E` would take the block for opened.
    let (c, gamma) = (1e-3, 0.1);
    let f = DMat2::from_cols(DVec2::new(1.0 - c, 0.0), DVec2::new(gamma, 1.0));
    let dx = 0.5;
    let mut p = concrete_block(dx, DVec2::new(10.5, 5.5));
    let parts = SolverParts {
        stress_split: StressSplit::VolumetricDeviatoric,
        ..concrete_parts(dx, 0.9, CellGrid::new(), koyna_law(dx), 0.0)
    };
    let mut s = TotalLagrangian::st_venant_kirchhoff()
        .into_solver(parts, &p)
        .unwrap();
    s.history.damage.fill(1.0);
    s.history.kappa.fill(1.0);
    for x in &mut p.position {
        *x = f * *x;
    }
    let mut acc = vec![DVec2::ZERO; p.len()];
    s.compute_rates(&p).unwrap();
    s.accelerations(&p, &mut acc);
    // Fully damaged, only the volumetric compression is left: `S = K (J -
    // 1) I` in the plane, `σ = F S Fᵀ / J`.
    let j = f.determinant();
    let bulk = s.material.bulk_modulus();
    let want = f * f.transpose() * (bulk * (j - 1.0) / j);
    let tol = 1e-6 * bulk * c;
    for (i, sigma) in s.stress().iter().enumerate() {
        let d = [
            sigma.xx - want.x_axis.x,
            sigma.yy - want.y_axis.y,
            sigma.xy - want.y_axis.x,
        ];
        assert!(
            d.iter().all(|d| d.abs() < tol),
            "particle {i} has {sigma:?}, want {want:?}"
        );
        // And the forces are those of the same stress: `P Bᵀ`, `P = F S`.
        let piola = f * (bulk * (j - 1.0));
        let got = s.piola_b.get(i);
        let want_pb = piola * s.b[i].transpose();
        let err = (got - want_pb).to_cols_array().map(f64::abs);
        let scale = want_pb
            .to_cols_array()
            .map(f64::abs)
            .into_iter()
            .fold(0.0, f64::max);
        assert!(
            err.iter().all(|&e| e < 1e-6 * scale),
            "P Bᵀ of particle {i}"
        );
    }
}

#[test]
fn tensile_bonds_of_a_damaged_block_hold_in_compression_and_break_when_pulled_apart() {
    let dx = 0.5;
    let law = koyna_law(dx);
    let p0 = concrete_block(dx, DVec2::new(10.5, 5.5));
    let parts = SolverParts {
        bond_rule: BondDamageRule::TENSILE,
        critical_damage: 0.999,
        ..concrete_parts(dx, 0.9, CellGrid::new(), law, 0.0)
    };
    let mut s = TotalLagrangian::small_strain()
        .into_solver(parts, &p0)
        .unwrap();
    assert!(s.reads_stretch);
    // Every particle fully damaged.
    s.history.damage.fill(0.999);
    s.damage_changed.fill(true);
    let strained = |e: f64| {
        let mut p = p0.clone();
        for x in &mut p.position {
            *x *= 1.0 + e;
        }
        p
    };
    let springs = |s: &TotalLagrangianSolver<_, _, _, _>| s.springs.clone().unwrap();
    // Compressed: every bond whole, none broken.
    s.update_bonds(&strained(-1e-3));
    let b = springs(&s);
    assert!(b.factors().iter().all(|&f| f == 1.0));
    assert_eq!(b.broken_fraction(), 0.0);
    // Stretched a little: each follows its damage, none broken.
    s.damage_changed.fill(false);
    s.update_bonds(&strained(1e-5));
    let b = springs(&s);
    assert!(b.factors().iter().all(|&f| (f - 0.001).abs() < 1e-12));
    assert_eq!(b.broken_fraction(), 0.0);
    assert!(!s.stale_rows.is_empty());
    // Stretched past ten threshold strains: broken for good.
    let e0 = s.law.threshold();
    s.update_bonds(&strained(11.0 * e0));
    s.update_bonds(&strained(-1e-3));
    let b = springs(&s);
    assert_eq!(b.broken_fraction(), 1.0);
    assert!(b.factors().iter().all(|&f| f == 0.0));
}

/// The force (N per m of thickness) on the upper part of a 22 × 12 block
/// (dx = 0.5 m) whose upper part is moved by `jump` (m) and whose middle
/// row, at y = 3 m, by half of it; with `damaged`, that row is fully
/// damaged (D = 0.999, the `Tensile` bond rule), so that it is a crack
/// band whose bonds to both sides are stretched when `jump` opens it.
fn force_across_band(jump: DVec2, damaged: bool, split: StressSplit) -> DVec2 {
    let dx = 0.5;
    let law = koyna_law(dx);
    let p0 = concrete_block(dx, DVec2::new(10.5, 5.5));
    let band = |y: f64| (y - 3.0).abs() < 0.25 * dx;
    let parts = SolverParts {
        bond_rule: BondDamageRule::TENSILE,
        critical_damage: 0.999,
        stress_split: split,
        can_damage: Some(p0.position.iter().map(|x| band(x.y)).collect()),
        ..concrete_parts(dx, 0.9, CellGrid::new(), law, 0.0)
    };
    let mut s = TotalLagrangian::small_strain()
        .into_solver(parts, &p0)
        .unwrap();
    let mut p = p0.clone();
    for (i, x) in p.position.iter_mut().enumerate() {
        let y = p0.position[i].y;
        if band(y) {
            *x += 0.5 * jump;
            if damaged {
                s.history.damage[i] = 0.999;
                s.history.kappa[i] = 1.0;
                s.damage_changed[i] = true;
            }
        } else if y > 3.0 {
            *x += jump;
        }
    }
    s.update_bonds(&p);
    let mut acc = vec![DVec2::ZERO; p.len()];
    s.compute_rates(&p).unwrap();
    s.accelerations(&p, &mut acc);
    (0..p.len())
        .filter(|&i| p0.position[i].y > 3.0 + 0.25 * dx)
        .map(|i| acc[i] * p.mass[i])
        .sum()
}

#[test]
fn a_fully_damaged_band_passes_what_its_residual_stiffness_passes() {
    let dx = 0.5;
    let m = FractureMaterial::koyna_concrete();
    let e0 = m.tensile_strength / m.young_modulus;
    let force = |jump: DVec2, split: StressSplit| {
        let cracked = force_across_band(jump, true, split);
        let intact = force_across_band(jump, false, split);
        println!("{split:?}, jump {jump:?} m: band {cracked:?} N/m, intact {intact:?} N/m");
        (cracked, intact)
    };
    // Opened by 2 threshold strains of the two rows and slid by half as
    // much: every bond across is stretched (f = 0.001, none broken). The
    // correction restores the gradient the weak bonds sample, so what
    // crosses is the band's degraded stress, (1 - D) of the intact, and
    // as much again from its faces' own weak bonds (measured 2.0e-3).
    let open = DVec2::new(0.5, 1.0) * (4.0 * e0 * dx);
    let (cracked, intact) = force(open, StressSplit::Isotropic);
    assert!(
        cracked.length() < 3e-3 * intact.length(),
        "an open band passes {cracked:?} N/m of the intact {intact:?}"
    );
    // Opened only, the spectral split degrades all of it too.
    let (cracked, intact) = force(DVec2::new(0.0, open.y), StressSplit::Spectral);
    assert!(cracked.length() < 3e-3 * intact.length(), "{cracked:?}");
    // Pushed shut, the band carries the intact compression exactly.
    let shut = DVec2::new(0.0, -4.0 * e0 * dx);
    let (cracked, intact) = force(shut, StressSplit::Spectral);
    assert!((cracked - intact).length() < 1e-6 * intact.length());
    // Opened and slid, the spectral split keeps the compressive principal
    // strain that the slip makes, and the band passes about a tenth of the
    // intact shear (docs/physics.md, "Crack closure").
    force(open, StressSplit::Spectral);
    // The volumetric–deviatoric split keeps only the pressure: opened and
    // slid, the band passes its residual, as the isotropic split does.
    let vd = StressSplit::VolumetricDeviatoric;
    let (cracked, intact) = force(open, vd);
    assert!(cracked.length() < 3e-3 * intact.length(), "{cracked:?}");
    // Pushed shut and slid by half as much, it passes the compression, at
    // the bulk modulus where the intact row has the P-wave modulus
    // (measured 0.67 of the intact force), and shear through the faces'
    // bonds across it, whole while compressed (measured 0.34 of the intact
    // shear): the closed band's interlock, not the split's.
    let (cracked, intact) = force(DVec2::new(-0.5 * shut.y, shut.y), vd);
    assert!(
        cracked.y > 0.5 * intact.y && cracked.y < 0.8 * intact.y,
        "{cracked:?}"
    );
    assert!(
        cracked.x.abs() < 0.5 * intact.x.abs(),
        "{cracked:?} {intact:?}"
    );
    // The frictional split adds the band's rubble: opened and slid it
    // passes nothing more; shut and slid, its shear grows with the
    // friction, from the volumetric–deviatoric split's (none) to the
    // intact block's (a friction the slip never reaches).
    let rubble = |friction: f64| StressSplit::Frictional { friction };
    let (cracked, intact) = force(open, rubble(0.7));
    assert!(cracked.length() < 3e-3 * intact.length(), "{cracked:?}");
    let shut_slid = DVec2::new(-0.5 * shut.y, shut.y);
    let (without, _) = force(shut_slid, vd);
    let (none, _) = force(shut_slid, rubble(0.0));
    assert!((none - without).length() < 1e-9 * without.length());
    let (stuck, intact) = force(shut_slid, rubble(1e3));
    assert!(
        (stuck - intact).length() < 1e-6 * intact.length(),
        "{stuck:?}"
    );
    let (some, _) = force(shut_slid, rubble(0.7));
    assert!(
        some.x.abs() > 1.05 * without.x.abs() && some.x.abs() < 0.95 * intact.x.abs(),
        "shear {} N/m between {} and {}",
        some.x,
        without.x,
        intact.x
    );
}

#[test]
fn a_weak_layer_damages_under_a_stretch_the_rest_of_the_block_carries() {
    use crate::damage::LocalStrength;
    let dx = 0.5;
    let mut p = concrete_block(dx, DVec2::new(10.5, 5.5));
    // The two bottom rows at half the concrete's strength.
    let factors: Vec<f64> = p
        .position
        .iter()
        .map(|x| if x.y < 0.75 { 0.5 } else { 1.0 })
        .collect();
    let law = LocalStrength::new(koyna_law(dx), factors.clone()).unwrap();
    let parts = concrete_parts(dx, 0.9, CellGrid::new(), law, 0.0);
    let mut s = TotalLagrangian::small_strain()
        .into_solver(parts, &p)
        .unwrap();
    // A uniform pull along y to 3/4 of the concrete's threshold.
    let k0 = koyna_law(dx).threshold();
    let unit = s.material.full_strain(&SymTensor2::new(0.0, 1.0, 0.0, 0.0));
    let strain = 0.75 * k0 / koyna_law(dx).equivalent_strain(&unit);
    for x in &mut p.position {
        x.y *= 1.0 + strain;
    }
    let mut acc = vec![DVec2::ZERO; p.len()];
    s.compute_rates(&p).unwrap();
    s.accelerations(&p, &mut acc);
    for (i, &f) in factors.iter().enumerate() {
        let d = s.history.damage[i];
        if f < 1.0 {
            assert!(d > 0.1, "weak particle {i} has damage {d}");
        } else {
            assert_eq!(d, 0.0, "particle {i} at {}", p.position[i]);
        }
    }
}
