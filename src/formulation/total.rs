//! Total-Lagrangian SPH: kernel and neighbours fixed in the reference
//! configuration (SPHinXsys, LAMMPS TLSPH), with Ganzenmüller hourglass
//! control.

use super::columns::{MatrixChunk, MatrixColumns};
#[cfg(target_arch = "x86_64")]
use super::lane_width::{LaneRows, Lanes, Neighbours, Octets, Quads};
use super::lanes::{self, LaneTable, LaneVectors, SlotMask};
#[cfg(target_arch = "x86_64")]
use super::simd::{F64x4, Mat2x4};
use super::updated::{invert_or_identity, outer};
use super::{
    build_bonds, closure_pair, ArtificialViscosity, DisplacementColumns, Formulation,
    FormulationSpec, SolverParts,
};
use crate::bonds::{BondStore, PseudoSprings};
use crate::damage::history::grow_damage;
use crate::damage::{advance_particle, DamageHistory, DamageLaw};
use crate::error::{Error, Result};
use crate::kernel::Kernel;
use crate::material::Constitutive;
use crate::neighbour::{NeighbourList, NeighbourSearch};
use crate::parallel::{self, SharedSlice};
use crate::particles::Particles;
use crate::tensor::SymTensor2;
use glam::{DMat2, DVec2};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, OnceLock};

/// Strain measure of the total-Lagrangian formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StrainMeasure {
    /// `ε = sym(F) - I`, `P = σ(ε)`: linear, not objective under large
    /// rotations.
    Small,
    /// Green–Lagrange `E = ½ (Fᵀ F - I)`, second Piola–Kirchhoff
    /// `S = C : E`, `P = F S` (St Venant–Kirchhoff): objective.
    GreenLagrange,
}

/// Options of the total-Lagrangian formulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TotalLagrangian {
    /// Strain measure and stress.
    pub strain: StrainMeasure,
    /// Hourglass-control coefficient `C_hg` (dimensionless; 0 turns it off).
    pub hourglass: f64,
    /// Monaghan artificial viscosity on the reference pairs (`None`: off).
    pub viscosity: Option<ArtificialViscosity>,
    /// Penalty contact between particles that are not reference neighbours
    /// and come closer than `contact_distance · dx` (`None`: no contact).
    pub contact_distance: Option<f64>,
}

impl TotalLagrangian {
    /// St Venant–Kirchhoff, no hourglass control, viscosity or contact: the
    /// energy-conserving scheme. Ganzenmüller's hourglass force is not
    /// derived from an energy; on the oscillating plate `C_hg = 10` removes
    /// about 6 % of the energy per period (and stiffens the bending, moving
    /// the H/10 period from +6 % to +1.4 % for that reason). Add it with
    /// [`TotalLagrangian::with_hourglass`] where zero-energy modes appear.
    pub fn st_venant_kirchhoff() -> Self {
        Self {
            strain: StrainMeasure::GreenLagrange,
            hourglass: 0.0,
            viscosity: None,
            contact_distance: None,
        }
    }

    /// Small strain (not objective: large rotations create spurious
    /// stress; on the oscillating plate it goes unstable within a period).
    pub fn small_strain() -> Self {
        Self {
            strain: StrainMeasure::Small,
            ..Self::st_venant_kirchhoff()
        }
    }

    /// The same options with hourglass coefficient `c`.
    pub fn with_hourglass(mut self, c: f64) -> Self {
        self.hourglass = c;
        self
    }

    /// The same options with penalty contact below `factor · dx`.
    pub fn with_contact(mut self, factor: f64) -> Self {
        self.contact_distance = Some(factor);
        self
    }
}

impl FormulationSpec for TotalLagrangian {
    type Solver<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw> =
        TotalLagrangianSolver<K, C, S, D>;

    fn into_solver<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw>(
        self,
        parts: SolverParts<K, C, S, D>,
        particles: &Particles,
    ) -> Result<Self::Solver<K, C, S, D>> {
        if !(self.hourglass.is_finite() && self.hourglass >= 0.0) {
            return Err(Error::invalid(
                "hourglass",
                self.hourglass,
                "must be finite and non-negative (0 turns hourglass control off)",
            ));
        }
        if let Some(v) = &self.viscosity {
            v.validate()?;
        }
        if let Some(c) = self.contact_distance {
            if !(c.is_finite() && c > 0.0 && c * parts.dx < parts.kernel.support_radius()) {
                return Err(Error::invalid(
                    "contact_distance",
                    c,
                    "must be positive and, times dx, below the kernel support radius",
                ));
            }
        }
        TotalLagrangianSolver::new(self, parts, particles)
    }
}

/// The total-Lagrangian solver for one kernel, material, search and
/// damage law.
#[derive(Debug, Clone)]
pub struct TotalLagrangianSolver<K, C, S, D> {
    opts: TotalLagrangian,
    law: D,
    history: DamageHistory,
    can_damage: Option<Vec<bool>>,
    /// Per block of the lane table: whether a particle of it may be
    /// damaged (`None`: all may), so that the four-lane update skips the
    /// damage test of blocks that cannot crack (a foundation of elastic
    /// rock).
    block_can_damage: Option<Vec<bool>>,
    springs: Option<PseudoSprings>,
    kernel: std::marker::PhantomData<K>,
    material: C,
    search: S,
    h: f64,
    dx: f64,
    beta: f64,
    young: f64,
    /// Bulk sound speed of the material (m/s), for the viscosity.
    sound_speed: f64,
    /// P-wave modulus of the material (Pa), for crack closure.
    p_wave_modulus: f64,
    /// Reference positions `X` (m), one array with the displacement
    /// columns' (and the integrator's, see `System::new`).
    reference: Arc<[DVec2]>,
    /// Reference neighbours (the pseudo-spring list).
    neighbours: NeighbourList,
    /// `∇_i W(X_i - X_j)` per reference pair.
    grad0: Vec<DVec2>,
    /// `V0_j f_ij B_iᵀ ∇_i W` per reference pair (corrected gradient times
    /// the neighbour's volume and the bond factor; m).
    grad_cv: Vec<DVec2>,
    /// `V0_j f_ij ∇_i W` per reference pair (m).
    grad_v: Vec<DVec2>,
    /// `W(|X_ij|)` per reference pair.
    w0: Vec<f64>,
    /// The reference pairs laid out for four-lane sums; its padding pair is
    /// the last entry of `grad_cv`, `grad_v` and `pair_volume`, kept zero.
    lanes: LaneTable,
    /// `grad_v` in the layout of `lanes`.
    grad_v_lanes: LaneVectors,
    /// `grad_cv` in the layout of `lanes`.
    grad_cv_lanes: LaneVectors,
    b: Vec<DMat2>,
    f: Vec<DMat2>,
    /// `P_i B_iᵀ` per particle (Pa): the Piola stress as the pair sums see
    /// it, entry by entry so that the lane passes load it directly.
    piola_b: MatrixColumns,
    /// The current displacements `x - X` (m), entry by entry, for the lane
    /// passes (left empty where those cannot run): filled by the
    /// integrator's closing pass where it can, else computed before each
    /// evaluation.
    displacement: DisplacementColumns,
    /// Whether `displacement` holds the particles of the next evaluation
    /// (set by `return_displacement_columns`, used up by the evaluation).
    displacement_current: bool,
    /// Whether a bond of the particle is damaged (factor below 1).
    damaged_row: Vec<bool>,
    /// Per reference pair, for the crack closure: `(1 - f_ij) M dx`
    /// (N/m per unit thickness) and the rest length (m) where the bond is
    /// weakened (`f_ij < 1`), zero elsewhere and at the padding pair.
    closure_pairs: Vec<DVec2>,
    /// `closure_pairs` in the layout of `lanes`.
    closure_lanes: LaneVectors,
    /// The slots of `closure_lanes` with a weakened bond in some lane.
    closure_mask: SlotMask,
    /// `V0_j f_ij` per reference pair (m²).
    pair_volume: Vec<f64>,
    /// Cauchy stress of each particle, computed from `f` and the damage
    /// when first asked for after a force evaluation (the step itself
    /// needs only `P`).
    stress: OnceLock<Vec<SymTensor2>>,
    /// Whether the last force evaluation's stresses were all finite.
    stress_finite: bool,
    contacts: NeighbourList,
    /// Whether every particle's correction `B` is out of date (before the
    /// first evaluation and after a restore).
    stale_all: bool,
    /// Particles whose correction `B` is out of date (a bond factor of
    /// theirs changed since it was computed), each listed once.
    stale_rows: Vec<usize>,
    /// Whether each particle's damage changed in the last update.
    damage_changed: Vec<bool>,
    /// The particles whose damage changed in the last update (scratch).
    changed_rows: Vec<usize>,
    /// The lane blocks of the stale rows (scratch).
    stale_blocks: Vec<usize>,
    /// The build the lane passes run in, chosen when the solver is made.
    build: lanes::Build,
    /// Rows the update and force lane blocks computed (test builds only).
    #[cfg(test)]
    lane_rows: [lanes::LaneCount; 2],
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw>
    TotalLagrangianSolver<K, C, S, D>
{
    fn new(opts: TotalLagrangian, parts: SolverParts<K, C, S, D>, p: &Particles) -> Result<Self> {
        let n = p.len();
        let kernel = parts.kernel;
        let mut search = parts.search;
        let mut neighbours = NeighbourList::default();
        search.search(&p.position, kernel.support_radius(), &mut neighbours)?;
        // Also checks that the list is a well-formed list of the particles.
        let lanes = LaneTable::new(&neighbours, n)?;
        let block_can_damage = parts.can_damage.as_ref().map(|c| {
            (0..lanes.blocks())
                .map(|b| {
                    let rows = b * lanes::LANES..(b + 1) * lanes::LANES;
                    c.get(rows).is_none_or(|r| r.contains(&true))
                })
                .collect()
        });
        let (sound_speed, p_wave_modulus) = (
            parts.material.bulk_sound_speed(),
            parts.material.p_wave_modulus(),
        );
        let x0: Arc<[DVec2]> = p.position.as_slice().into();
        let mut grad0 = vec![DVec2::ZERO; neighbours.pair_count()];
        let mut w0 = vec![0.0; neighbours.pair_count()];
        for i in 0..n {
            for k in neighbours.offsets[i]..neighbours.offsets[i + 1] {
                let x_ij = x0[i] - x0[neighbours.indices[k] as usize];
                grad0[k] = kernel.gradient(x_ij);
                w0[k] = kernel.value(x_ij.length());
            }
        }
        let springs = if D::ACTIVE || !parts.pre_cracks.is_empty() {
            Some(build_bonds(
                parts.bond_rule,
                parts.critical_damage,
                &parts.pre_cracks,
                &neighbours,
                &x0,
            )?)
        } else {
            None
        };
        let (kb, g) = (
            parts.material.bulk_modulus(),
            parts.material.shear_modulus(),
        );
        let mut s = Self {
            history: DamageHistory::new(n, parts.damage.threshold()),
            can_damage: parts.can_damage.clone(),
            block_can_damage,
            law: parts.damage,
            springs,
            opts,
            kernel: std::marker::PhantomData,
            material: parts.material,
            search,
            h: kernel.smoothing_length(),
            dx: parts.dx,
            beta: parts.stiffness_damping,
            young: 9.0 * kb * g / (3.0 * kb + g),
            sound_speed,
            p_wave_modulus,
            displacement: DisplacementColumns::new(x0.clone()),
            displacement_current: false,
            reference: x0,
            neighbours,
            lanes,
            grad_v_lanes: LaneVectors::default(),
            grad_cv_lanes: LaneVectors::default(),
            grad_cv: vec![DVec2::ZERO; grad0.len() + 1],
            closure_pairs: vec![DVec2::ZERO; grad0.len() + 1],
            grad_v: vec![DVec2::ZERO; grad0.len() + 1],
            pair_volume: vec![0.0; grad0.len() + 1],
            grad0,
            w0,
            b: vec![DMat2::IDENTITY; n],
            f: vec![DMat2::IDENTITY; n],
            damaged_row: vec![false; n],
            closure_lanes: LaneVectors::default(),
            closure_mask: SlotMask::default(),
            piola_b: MatrixColumns::filled(n, DMat2::ZERO),
            stress: OnceLock::new(),
            stress_finite: true,
            contacts: NeighbourList::default(),
            stale_all: true,
            stale_rows: Vec::new(),
            damage_changed: vec![false; n],
            changed_rows: Vec::new(),
            stale_blocks: Vec::new(),
            build: lanes::Build::detect(),
            #[cfg(test)]
            lane_rows: Default::default(),
        };
        s.update_correction(p);
        Ok(s)
    }

    /// Interaction factor of reference pair `k` (1 without bonds).
    #[inline]
    fn weight(&self, k: usize) -> f64 {
        match &self.springs {
            Some(s) => s.factor(k),
            None => 1.0,
        }
    }

    /// `B_i = (Σ_j f_ij V0_j (X_j - X_i) ⊗ ∇W_ij)⁻¹`, the pair weights
    /// `V0_j f_ij B_iᵀ ∇W_ij`, `V0_j f_ij ∇W_ij` and the closure terms of the
    /// particles marked stale (every particle in parallel, or the few
    /// listed, one by one); with bonds, broken pairs drop out, so crack
    /// faces are corrected as free surfaces.
    fn update_correction(&mut self, p: &Particles) {
        use rayon::prelude::*;
        if !self.stale_all && self.stale_rows.is_empty() {
            return;
        }
        let mut b = std::mem::take(&mut self.b);
        let mut damaged_row = std::mem::take(&mut self.damaged_row);
        let mut pairs: PairWeights<Vec<f64>, Vec<DVec2>> = PairWeights {
            pair_volume: std::mem::take(&mut self.pair_volume),
            grad_v: std::mem::take(&mut self.grad_v),
            grad_cv: std::mem::take(&mut self.grad_cv),
            closure: std::mem::take(&mut self.closure_pairs),
        };
        let nl = &self.neighbours;
        if self.stale_all {
            let this = &*self;
            let pv = parallel::SharedSlice::new(&mut pairs.pair_volume);
            let gv = parallel::SharedSlice::new(&mut pairs.grad_v);
            let gc = parallel::SharedSlice::new(&mut pairs.grad_cv);
            let cl = parallel::SharedSlice::new(&mut pairs.closure);
            (b.par_iter_mut(), damaged_row.par_iter_mut())
                .into_par_iter()
                .with_min_len(parallel::MIN_LEN)
                .enumerate()
                .for_each(|(i, (bi, di))| {
                    let row = nl.offsets[i]..nl.offsets[i + 1];
                    // SAFETY: row `i`'s pairs are written by this task only.
                    let out = unsafe {
                        PairWeights {
                            pair_volume: pv.range_mut(row.clone()),
                            grad_v: gv.range_mut(row.clone()),
                            grad_cv: gc.range_mut(row.clone()),
                            closure: cl.range_mut(row),
                        }
                    };
                    (*bi, *di) = this.correction_row(p, i, out);
                });
        } else {
            for &i in &self.stale_rows {
                let row = nl.offsets[i]..nl.offsets[i + 1];
                let out = PairWeights {
                    pair_volume: &mut pairs.pair_volume[row.clone()],
                    grad_v: &mut pairs.grad_v[row.clone()],
                    grad_cv: &mut pairs.grad_cv[row.clone()],
                    closure: &mut pairs.closure[row],
                };
                (b[i], damaged_row[i]) = self.correction_row(p, i, out);
            }
        }
        self.b = b;
        self.damaged_row = damaged_row;
        self.pair_volume = pairs.pair_volume;
        self.grad_v = pairs.grad_v;
        self.grad_cv = pairs.grad_cv;
        self.closure_pairs = pairs.closure;
        let table = &self.lanes;
        if self.stale_all {
            let copies = [
                (&mut self.grad_v_lanes, &self.grad_v),
                (&mut self.grad_cv_lanes, &self.grad_cv),
                (&mut self.closure_lanes, &self.closure_pairs),
            ];
            for (lanes, field) in copies {
                lanes.refresh_all(table, field);
            }
            self.closure_mask.refresh_all(table, &self.closure_lanes);
        } else {
            // Rows turn stale only in `update_bonds`, which has copied their
            // closure terms (the same as recomputed here) already.
            (self.grad_v_lanes).refresh_rows(table, &self.grad_v, &self.stale_rows);
            (self.grad_cv_lanes).refresh_rows(table, &self.grad_cv, &self.stale_rows);
        }
        self.stale_all = false;
        self.stale_rows.clear();
    }

    /// Particle `i`'s correction `B_i` and whether a bond of it is damaged;
    /// writes its pairs' `V0_j f_ij`, `V0_j f_ij ∇W_ij`,
    /// `V0_j f_ij B_iᵀ ∇W_ij` and closure terms (the row's entries of the
    /// solver's `pair_volume`, `grad_v`, `grad_cv` and `closure_pairs`).
    #[inline]
    fn correction_row(
        &self,
        p: &Particles,
        i: usize,
        out: PairWeights<&mut [f64], &mut [DVec2]>,
    ) -> (DMat2, bool) {
        let nl = &self.neighbours;
        let row = nl.offsets[i]..nl.offsets[i + 1];
        let mut m = DMat2::ZERO;
        let mut damaged = false;
        let pairs = row
            .clone()
            .zip(out.pair_volume.iter_mut())
            .zip(out.grad_v)
            .zip(out.closure);
        for (((k, pv), gv), cl) in pairs {
            let j = nl.indices[k] as usize;
            let w = self.weight(k);
            damaged |= w < 1.0;
            let v = p.volume[j] * w;
            m += outer(self.reference[j] - self.reference[i], self.grad0[k]) * v;
            *pv = v;
            *gv = self.grad0[k] * v;
            *cl = self.closure_terms(k);
        }
        let b = invert_or_identity(m);
        let bt = b.transpose();
        for ((k, gc), &pv) in row.zip(out.grad_cv).zip(out.pair_volume.iter()) {
            *gc = (bt * self.grad0[k]) * pv;
        }
        (b, damaged)
    }

    /// The closure terms of reference pair `k` (see `closure_pairs`) with
    /// the current bond factors.
    #[inline]
    fn closure_terms(&self, k: usize) -> DVec2 {
        match &self.springs {
            // `closure_pair`'s factor `(1 - f) M dx`, as it rounds it.
            Some(s) if s.factor(k) < 1.0 => DVec2::new(
                (1.0 - s.factor(k)) * self.p_wave_modulus * self.dx,
                s.reference_length(k),
            ),
            _ => DVec2::ZERO,
        }
    }

    /// `Σ_j V0_j (f_j - f_i) ⊗ B_iᵀ ∇W_ij` for a vector field `f`.
    #[inline]
    fn ref_gradient(&self, field: &[DVec2], i: usize) -> DMat2 {
        let mut m = DMat2::ZERO;
        let nl = &self.neighbours;
        for k in nl.offsets[i]..nl.offsets[i + 1] {
            let j = nl.indices[k] as usize;
            m += outer(field[j] - field[i], self.grad_cv[k]);
        }
        m
    }

    /// Elastic stress for deformation gradient `f` and damage `damage`,
    /// damping excluded: the Cauchy stress `σ = (1 - D) C : ε` for small
    /// strain, the second Piola–Kirchhoff stress `S = (1 - D) C : E` for
    /// Green–Lagrange (Pa).
    #[inline]
    fn elastic_stress(&self, strain: &SymTensor2, damage: f64) -> SymTensor2 {
        // Secant damage: σ = (1 - D) C : ε.
        let s = self.material.stress(strain);
        if D::ACTIVE {
            s * (1.0 - damage)
        } else {
            s
        }
    }

    /// First Piola–Kirchhoff stress (in-plane, Pa) for a deformation
    /// gradient `f` with strain `strain` (its [`Self::strain_of`]), its rate
    /// `f_dot` and damage `damage`; the stiffness damping uses the damaged
    /// stiffness.
    #[inline(always)]
    fn piola_of(&self, f: DMat2, strain: &SymTensor2, f_dot: DMat2, damage: f64) -> DMat2 {
        let keep = 1.0 - damage;
        let mut s = self.elastic_stress(strain, damage).to_mat2();
        if self.beta > 0.0 {
            let rate = match self.opts.strain {
                StrainMeasure::Small => SymTensor2::from_mat2_sym(f_dot, 0.0),
                StrainMeasure::GreenLagrange => {
                    SymTensor2::from_mat2_sym(f_dot.transpose() * f, 0.0)
                }
            };
            s += self.material.stress(&rate).to_mat2() * (self.beta * keep);
        }
        match self.opts.strain {
            StrainMeasure::Small => s,
            StrainMeasure::GreenLagrange => f * s,
        }
    }

    /// Cauchy stress (Pa) for deformation gradient `f` and damage
    /// `damage`, damping excluded: `σ = F S Fᵀ / J` for Green–Lagrange.
    #[inline]
    fn cauchy_of(&self, f: DMat2, damage: f64) -> SymTensor2 {
        let s = self.elastic_stress(&self.strain_of(f), damage);
        match self.opts.strain {
            StrainMeasure::Small => s,
            StrainMeasure::GreenLagrange => {
                let j = f.determinant();
                let sig = f * s.to_mat2() * f.transpose() * (1.0 / j);
                SymTensor2::from_mat2_sym(sig, s.zz / j)
            }
        }
    }

    /// Internal force density of particle `i` (N/m³ per unit thickness)
    /// from the products `piola_b` of the Piola stresses with the
    /// transposed corrections (`P_j B_jᵀ`) and deformation gradients `f` at
    /// current positions `x`, hourglass control included: `Σ_j V0_j f_ij
    /// (P_i B_iᵀ + P_j B_jᵀ) ∇W_ij`. `per_pair(k, j)` is called for every
    /// reference pair `k = (i, j)` in the same pass, for the terms the
    /// caller adds.
    #[inline]
    fn force_of<B: Fn(usize) -> DMat2, P: FnMut(usize, usize)>(
        &self,
        x: &[DVec2],
        piola_b: B,
        f: &[DMat2],
        i: usize,
        mut per_pair: P,
    ) -> DVec2 {
        let nl = &self.neighbours;
        let mut a = DVec2::ZERO;
        let chg = self.opts.hourglass;
        let pbi = piola_b(i);
        for k in nl.offsets[i]..nl.offsets[i + 1] {
            let j = nl.indices[k] as usize;
            add_stress_term(&mut a, pbi + piola_b(j), self.grad_v[k]);
            per_pair(k, j);
            if chg > 0.0 {
                let vw = self.pair_volume[k];
                let x_ij = x[i] - x[j];
                let r = x_ij.length();
                if r > 0.0 {
                    let big = self.reference[i] - self.reference[j];
                    let gamma = (f[i] + f[j]) * big * 0.5 - x_ij;
                    let r0sq = big.length_squared();
                    let c = chg * self.young * vw * self.w0[k] / (r0sq + 0.01 * self.h * self.h);
                    a += x_ij * (c * gamma.dot(x_ij) / (r * r));
                }
            }
        }
        a
    }

    /// Deformation gradient, its rate, damage (when active), Piola and
    /// stress of every particle, in one parallel pass; returns the number
    /// of particles whose damage changed. Records whether every stress is
    /// finite (the Cauchy stress is then finite too, unless `det F = 0`,
    /// which is tested as well).
    fn update_particles(&mut self, p: &Particles) -> usize {
        const C: usize = lanes::CHUNK;
        let build = self.build;
        let mut f = std::mem::take(&mut self.f);
        let mut piola_b = std::mem::take(&mut self.piola_b);
        let mut kappa = std::mem::take(&mut self.history.kappa);
        let mut damage = std::mem::take(&mut self.history.damage);
        let mut dissipated = std::mem::take(&mut self.history.dissipated);
        let mut changed = std::mem::take(&mut self.damage_changed);
        let kernel = UpdateRows { solver: &*self, p };
        let n = f.len();
        let [pa, pb, pc, pd] = &mut piola_b.e;
        let (f_s, kappa_s, damage_s, dissipated_s, changed_s) = (
            SharedSlice::new(&mut f),
            SharedSlice::new(&mut kappa),
            SharedSlice::new(&mut damage),
            SharedSlice::new(&mut dissipated),
            SharedSlice::new(&mut changed),
        );
        let pb_s = [pa, pb, pc, pd].map(|e| SharedSlice::new(e));
        let (count, finite) = parallel::map_reduce_ranges(
            n,
            C,
            (0, true),
            |rows| {
                // SAFETY: each chunk index is visited once, and the
                // chunks' ranges are disjoint.
                let out = unsafe {
                    UpdateOut {
                        f: f_s.range_mut(rows.clone()),
                        piola_b: MatrixChunk {
                            e: [
                                pb_s[0].range_mut(rows.clone()),
                                pb_s[1].range_mut(rows.clone()),
                                pb_s[2].range_mut(rows.clone()),
                                pb_s[3].range_mut(rows.clone()),
                            ],
                        },
                        kappa: kappa_s.range_mut(rows.clone()),
                        damage: damage_s.range_mut(rows.clone()),
                        dissipated: dissipated_s.range_mut(rows.clone()),
                        changed: changed_s.range_mut(rows.clone()),
                    }
                };
                lanes::run(&kernel, build, rows.start, out)
            },
            |a, b| (a.0 + b.0, a.1 & b.1),
        );
        self.f = f;
        self.piola_b = piola_b;
        self.stress = OnceLock::new();
        self.stress_finite = finite;
        self.history.kappa = kappa;
        self.history.damage = damage;
        self.history.dissipated = dissipated;
        self.damage_changed = changed;
        count
    }

    /// [`Self::update_particles`] for rows `first..` (as many as `out`
    /// holds): `F - I` and `Ḟ` (with `DAMP`) of full blocks four lanes at a
    /// time with `wide` (AVX2), of the others row by row; then each row's
    /// damage and stress. Returns how many particles' damage changed and
    /// whether every `P` and `F` is finite with `det F ≠ 0`.
    #[inline(always)]
    fn update_rows<const DAMP: bool>(
        &self,
        p: &Particles,
        first: usize,
        mut out: UpdateOut<'_>,
        build: lanes::Build,
    ) -> (usize, bool) {
        let n = out.f.len();
        let wide = build.wide() && self.lanes_fit(p);
        let (mut count, mut finite) = (0, true);
        let mut r = 0;
        while r < n {
            let i0 = first + r;
            #[cfg(target_arch = "x86_64")]
            if wide && i0 / lanes::LANES < self.lanes.blocks() && r + lanes::LANES <= n {
                // Four lanes: eight (two blocks at once) gained nothing here,
                // where the per-row stress update outweighs the pair sums.
                let rows = Quads::new(&self.lanes, &self.grad_cv_lanes, i0 / lanes::LANES);
                let (m, n) = self.deformation_lanes::<_, DAMP>(p, i0, rows);
                let grads = (Mat2x4::from_entries(m), Mat2x4::from_entries(n));
                let (ch, ok) = self.stress_block::<DAMP>(p, i0, grads, &mut out, r);
                count += ch;
                finite &= ok;
                r += lanes::LANES;
                continue;
            }
            let _ = wide;
            let (g, g_dot) = if DAMP {
                self.displacement_and_velocity_gradients(p, i0)
            } else {
                (self.ref_gradient_displacement(p, i0), DMat2::ZERO)
            };
            let (ch, ok) = self.update_row(p, i0, g, g_dot, &mut out, r);
            count += usize::from(ch);
            finite &= ok;
            r += 1;
        }
        (count, finite)
    }

    /// Damage and Piola stress of particle `i` (row `r` of `out`) from
    /// `F - I = g` and `Ḟ = g_dot`; returns whether its damage changed and
    /// whether `P` and `F` are finite with `det F ≠ 0`.
    #[inline(always)]
    fn update_row(
        &self,
        p: &Particles,
        i: usize,
        g: DMat2,
        g_dot: DMat2,
        out: &mut UpdateOut<'_>,
        r: usize,
    ) -> (bool, bool) {
        // F is kept in a local and stored once: reading it back through
        // the output made the compiler reload it with loads that straddle
        // its two stores, which stalls store forwarding.
        let f = DMat2::IDENTITY + g;
        out.f[r] = f;
        let strain = self.strain_of(f);
        let mut changed = false;
        if D::ACTIVE && self.can_damage.as_ref().is_none_or(|c| c[i]) {
            changed = advance_particle(
                &self.law,
                &self.material,
                &strain,
                p.volume[i],
                &mut out.kappa[r],
                &mut out.damage[r],
                &mut out.dissipated[r],
            );
        }
        out.changed[r] = changed;
        let d = if D::ACTIVE { out.damage[r] } else { 0.0 };
        let pk = self.piola_of(f, &strain, g_dot, d);
        out.piola_b.set(r, pk * self.b[i].transpose());
        (
            changed,
            pk.is_finite() && f.is_finite() && f.determinant() != 0.0,
        )
    }

    /// `F - I` and `Ḟ` ([`Self::displacement_and_velocity_gradients`], `Ḟ`
    /// zero unless `DAMP`) of the rows `i0..` of `rows` (one block of four,
    /// or two as eight lanes), one lane per row, term for term: the
    /// entries `[xx, xy, yx, yy]` of each. AVX2 only (AVX-512F for eight
    /// lanes).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn deformation_lanes<R: LaneRows, const DAMP: bool>(
        &self,
        p: &Particles,
        i0: usize,
        rows: R,
    ) -> ([R::V; 4], [R::V; 4]) {
        type V<R> = <R as LaneRows>::V;
        let (u, v) = (self.displacement.columns(), &p.velocity[..]);
        debug_assert!(i0 + V::<R>::N <= u.len());
        // SAFETY: rows `i0..i0 + N` are full blocks of rows below the
        // particle count, the length of the columns and of the velocities
        // (checked by `lanes_fit`).
        let (uix, uiy, (vix, viy)) = unsafe {
            (
                V::<R>::load_unchecked(&u.x, i0),
                V::<R>::load_unchecked(&u.y, i0),
                V::<R>::load_pairs_unchecked(v, i0),
            )
        };
        let z = V::<R>::zero();
        let (mut m, mut n) = ([z; 4], [z; 4]);
        for s in 0..rows.len() {
            // SAFETY: `s < len()`.
            let (j, gx, gy) = unsafe { rows.slot(s) };
            // SAFETY: every neighbour in the lane table is below the
            // particle count, the length of every column (checked by
            // `lanes_fit`).
            let ((ujx, ujy), (vjx, vjy)) = unsafe {
                let vj = if DAMP { j.load_pairs(v) } else { (z, z) };
                (j.load_columns(u), vj)
            };
            // `add_outer`: [a g.x | a g.y] with a = u_j - u_i, added
            // entry by entry with fused multiply–adds.
            let (ax, ay) = (ujx - uix, ujy - uiy);
            m[0] = ax.mul_add(gx, m[0]);
            m[1] = ay.mul_add(gx, m[1]);
            m[2] = ax.mul_add(gy, m[2]);
            m[3] = ay.mul_add(gy, m[3]);
            if DAMP {
                let (bx, by) = (vjx - vix, vjy - viy);
                n[0] = bx.mul_add(gx, n[0]);
                n[1] = by.mul_add(gx, n[1]);
                n[2] = bx.mul_add(gy, n[2]);
                n[3] = by.mul_add(gy, n[3]);
            }
        }
        (m, n)
    }

    /// [`Self::update_row`] for the four rows `i0..i0 + 4` (rows `r..r +
    /// 4` of `out`) from their `F - I = g` and `Ḟ = g_dot` (zero unless
    /// `DAMP`), one lane per row: the same operations in the same order.
    /// The damage law runs lane by lane; the material's stress is taken
    /// lane by lane too, through [`Self::stress_lanes`]. Returns how many
    /// of the four particles' damage changed, and whether every `P` and
    /// `F` is finite with `det F ≠ 0`. AVX2 only.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn stress_block<const DAMP: bool>(
        &self,
        p: &Particles,
        i0: usize,
        (g, g_dot): (Mat2x4, Mat2x4),
        out: &mut UpdateOut<'_>,
        r: usize,
    ) -> (usize, bool) {
        use super::simd::F64x4;
        const L: usize = lanes::LANES;
        #[cfg(test)]
        self.lane_rows[0].add(L);
        let eye = Mat2x4::identity();
        let f = eye.add(&g);
        out.f[r..r + L].copy_from_slice(&f.to_array());
        let green = matches!(self.opts.strain, StrainMeasure::GreenLagrange);
        let strain = if green {
            f.transpose()
                .mul(&f)
                .sub(&eye)
                .scale(F64x4::splat(0.5))
                .symmetric_part()
        } else {
            f.sub(&eye).symmetric_part()
        };
        let mut count = 0;
        // A block none of whose particles may be damaged skips the test
        // (which would pass to no effect there).
        let damageable = (self.block_can_damage.as_ref()).is_none_or(|c| c[i0 / L]);
        let keep = if D::ACTIVE && !damageable {
            out.changed[r..r + L].fill(false);
            F64x4::splat(1.0) - F64x4::load(&out.damage[r..])
        } else if D::ACTIVE {
            // advance_particle for the four: its test for the four at once,
            // then the update where the test passes.
            let e = strain.map(F64x4::to_array);
            let strain_of = |l: usize| SymTensor2::new(e[0][l], e[1][l], e[2][l], 0.0);
            let full = self.material.full_strain_x4(e);
            let kappa: [f64; L] = std::array::from_fn(|l| out.kappa[r + l]);
            let grows = self.law.exceeds_x4(full, kappa);
            out.changed[r..r + L].fill(false);
            for l in (0..L).filter(|&l| grows[l]) {
                let (i, row) = (i0 + l, r + l);
                if self.can_damage.as_ref().is_none_or(|c| c[i]) {
                    let changed = grow_damage(
                        &self.law,
                        &self.material,
                        &strain_of(l),
                        p.volume[i],
                        &mut out.kappa[row],
                        &mut out.damage[row],
                        &mut out.dissipated[row],
                    );
                    out.changed[row] = changed;
                    count += usize::from(changed);
                }
            }
            F64x4::splat(1.0) - F64x4::load(&out.damage[r..])
        } else {
            out.changed[r..r + L].fill(false);
            F64x4::splat(1.0) - F64x4::zero()
        };
        let [sxx, syy, sxy] = self.stress_lanes(strain);
        let mut s = if D::ACTIVE {
            Mat2x4::symmetric(sxx * keep, syy * keep, sxy * keep)
        } else {
            Mat2x4::symmetric(sxx, syy, sxy)
        };
        if DAMP {
            let rate = if green {
                g_dot.transpose().mul(&f).symmetric_part()
            } else {
                g_dot.symmetric_part()
            };
            let [rxx, ryy, rxy] = self.stress_lanes(rate);
            let bk = F64x4::splat(self.beta) * keep;
            s = s.add(&Mat2x4::symmetric(rxx, ryy, rxy).scale(bk));
        }
        let pk = if green { f.mul(&s) } else { s };
        let bt = Mat2x4::load(&self.b[i0..]).transpose();
        pk.mul(&bt).store_columns(&mut out.piola_b, r);
        let finite = F64x4::all_finite(&pk.entries())
            && F64x4::all_finite(&f.entries())
            && f.determinant().all_non_zero();
        (count, finite)
    }

    /// The material's in-plane stress `[xx, yy, xy]` (Pa) for in-plane
    /// strains `[xx, yy, xy]` with `zz = 0`, one lane per strain, each
    /// exactly `Constitutive::stress` of its strain
    /// ([`Constitutive::in_plane_stress_x4`]).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn stress_lanes(&self, e: [F64x4; 3]) -> [F64x4; 3] {
        let s = self.material.in_plane_stress_x4(e.map(F64x4::to_array));
        s.map(|c| F64x4::load(&c))
    }

    /// The strain measure of deformation gradient `f`.
    #[inline(always)]
    fn strain_of(&self, f: DMat2) -> SymTensor2 {
        match self.opts.strain {
            StrainMeasure::Small => SymTensor2::from_mat2_sym(f - DMat2::IDENTITY, 0.0),
            StrainMeasure::GreenLagrange => {
                SymTensor2::from_mat2_sym((f.transpose() * f - DMat2::IDENTITY) * 0.5, 0.0)
            }
        }
    }

    /// New bond factors from the damage of the particles that changed; the
    /// particles whose factors changed get their correction recomputed
    /// before the next force evaluation.
    fn update_bonds(&mut self) {
        if let Some(s) = &mut self.springs {
            let changed = &mut self.changed_rows;
            set_indices(&self.damage_changed, changed);
            // Rows already stale (all of them, after a restore) are
            // recomputed anyway; only the newly touched are listed.
            s.update_around(&self.history.damage, changed, &mut self.stale_rows);
            if self.stale_all {
                self.stale_rows.clear();
            }
            // The closure of this evaluation's forces sees the new factors
            // already (the correction, from the next evaluation on).
            let nl = &self.neighbours;
            for &i in &self.stale_rows {
                for k in nl.offsets[i]..nl.offsets[i + 1] {
                    self.closure_pairs[k] = self.closure_terms(k);
                }
            }
            let (table, stale) = (&self.lanes, &self.stale_rows);
            (self.closure_lanes).refresh_rows(table, &self.closure_pairs, stale);
            let blocks = &mut self.stale_blocks;
            table.blocks_of(stale, blocks);
            (self.closure_mask).refresh_blocks(table, &self.closure_lanes, blocks);
        }
    }

    fn is_reference_pair(&self, i: usize, j: u32) -> bool {
        self.neighbours.neighbours(i).binary_search(&j).is_ok()
    }
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw>
    TotalLagrangianSolver<K, C, S, D>
{
    /// Acceleration (m/s²) of particle `i` from the internal force, the
    /// viscosity, crack closure and contact, row by row.
    fn force_row(&self, p: &Particles, i: usize) -> DVec2 {
        let contact = self.opts.contact_distance.map(|c| c * self.dx);
        let viscosity = self.opts.viscosity;
        let c0 = self.sound_speed;
        // Viscosity gathered in the force's pass.
        let (xi, vi, rho_i) = (p.position[i], p.velocity[i], p.density[i]);
        let mut visc = DVec2::ZERO;
        let pb = |j| self.piola_b.get(j);
        let mut a = self.force_of(&p.position, pb, &self.f, i, |k, j| {
            if let Some(av) = viscosity {
                let x_ij = xi - p.position[j];
                let rho_j = p.density[j];
                let rho_bar = 0.5 * (rho_i + rho_j);
                let pi = av.pi_fused(vi - p.velocity[j], x_ij, self.h, c0, rho_bar);
                if pi != 0.0 {
                    // m_j f_ij ∇W = ρ0_j (V0_j f_ij ∇W).
                    let (g, s) = (self.grad_v[k], pi * rho_j);
                    visc = DVec2::new(g.x.mul_add(s, visc.x), g.y.mul_add(s, visc.y));
                }
            }
        });
        a -= visc * rho_i;
        a += self.closure_of(p, i);
        if let Some(d) = contact {
            // Penalty E (d - r) per unit thickness, along the pair.
            for &j in self.contacts.neighbours(i) {
                if self.is_reference_pair(i, j) {
                    continue;
                }
                let x_ij = p.position[i] - p.position[j as usize];
                let r = x_ij.length();
                if r > 0.0 && r < d {
                    a += x_ij * (self.young * (d - r) / (r * p.volume[i]));
                }
            }
        }
        a * (1.0 / p.density[i])
    }

    /// The crack closure of particle `i` as its force sum adds it
    /// (`(0.5 / m_i) ρ_i Σ` of the penalty of its weakened bonds that are
    /// shorter than at rest; N/m³ per unit thickness times `ρ_i`, like the
    /// sum it joins): zero for a row without weakened bonds.
    #[inline]
    fn closure_of(&self, p: &Particles, i: usize) -> DVec2 {
        let (Some(springs), true) = (&self.springs, self.damaged_row[i]) else {
            return DVec2::ZERO;
        };
        let nl = &self.neighbours;
        let xi = p.position[i];
        let mut close = DVec2::ZERO;
        // Bonds are the reference pairs: same CSR positions.
        for k in nl.offsets[i]..nl.offsets[i + 1] {
            let w = self.weight(k);
            if w < 1.0 {
                let x_ij = xi - p.position[nl.indices[k] as usize];
                let r0 = springs.reference_length(k);
                close += closure_pair(x_ij, w, r0, self.p_wave_modulus, self.dx);
            }
        }
        close * (0.5 / p.mass[i]) * p.density[i]
    }

    /// Accelerations of rows `first..first + out.len()` (`first` a multiple
    /// of [`lanes::LANES`]): in a wide `build`, full blocks four lanes at a
    /// time, or two blocks with as many slots as eight lanes where the
    /// build has AVX-512F; the tail row by row. Without hourglass control
    /// and contact only.
    #[inline(always)]
    fn force_rows(&self, p: &Particles, first: usize, out: &mut [DVec2], build: lanes::Build) {
        let wide = build.wide() && self.lanes_fit(p) && self.piola_b.len() == self.reference.len();
        let mut r = 0;
        while r < out.len() {
            let i0 = first + r;
            let b = i0 / lanes::LANES;
            let end = (r + lanes::LANES).min(out.len());
            #[cfg(target_arch = "x86_64")]
            if wide && b < self.lanes.blocks() {
                let (av, with_viscosity) = match self.opts.viscosity {
                    Some(av) => (av, true),
                    None => (ArtificialViscosity::seed(), false),
                };
                // The viscosity in a loop of its own where there are 16
                // vector registers (AVX2); with AVX-512's 32, one loop.
                let visc = (av, !build.eight());
                let (t, grads, close) = (&self.lanes, &self.grad_v_lanes, &self.closure_lanes);
                let pair = Octets::new(t, grads, b).zip(Octets::new(t, close, b));
                if let (true, Some(rows), true) = (build.eight(), pair, r + 8 <= out.len()) {
                    let weak = [self.closure_mask.block(b), self.closure_mask.block(b + 1)];
                    let out = &mut out[r..r + 8];
                    match with_viscosity {
                        true => self.force_lanes::<_, true>(p, i0, rows, weak, visc, out),
                        false => self.force_lanes::<_, false>(p, i0, rows, weak, visc, out),
                    }
                    r += 8;
                    continue;
                }
                let rows = (Quads::new(t, grads, b), Quads::new(t, close, b));
                let weak = [self.closure_mask.block(b); 2];
                let out = &mut out[r..end];
                match with_viscosity {
                    true => self.force_lanes::<_, true>(p, i0, rows, weak, visc, out),
                    false => self.force_lanes::<_, false>(p, i0, rows, weak, visc, out),
                }
                r = end;
                continue;
            }
            let _ = (wide, build);
            for (o, i) in out[r..end].iter_mut().zip(i0..) {
                *o = self.force_row(p, i);
            }
            r = end;
        }
    }

    /// Whether the particle arrays and the displacement columns have the
    /// length the lane table was built for, which the unchecked loads of
    /// the lane passes rely on (the force pass checks the Piola columns as
    /// well: the update pass takes them out while it writes them), and the
    /// particles are few enough for the gathers of vectors (below 2³⁰:
    /// their indices are doubled as `i32`).
    #[inline]
    fn lanes_fit(&self, p: &Particles) -> bool {
        let n = self.reference.len();
        n < 1 << 30
            && p.position.len() == n
            && p.velocity.len() == n
            && p.density.len() == n
            && self.displacement.len() == n
    }

    /// [`Self::force_row`] for the rows `i0..` of `rows` (one block of
    /// four, or two as eight lanes), without hourglass control and contact,
    /// with viscosity `av` if `VISC` and, where one of the rows is damaged,
    /// their crack closure ([`Self::closure_of`], summed over `close`, the
    /// same rows over the closure terms, in the slots that `weak`, the
    /// closure mask's words of the rows' blocks, marks in either block;
    /// the others add only zeros): the same operations in the same order,
    /// one lane per row. With `split`, the viscosity is summed in a second
    /// loop over the slots, after the stress (its own sum, so the same
    /// results). Writes `out[0..N]`. AVX2 only (AVX-512F for eight lanes).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn force_lanes<R: LaneRows, const VISC: bool>(
        &self,
        p: &Particles,
        i0: usize,
        (rows, close): (R, R),
        weak: [&[u64]; 2],
        (av, split): (ArtificialViscosity, bool),
        out: &mut [DVec2],
    ) {
        type V<R> = <R as LaneRows>::V;
        let n = V::<R>::N;
        #[cfg(test)]
        self.lane_rows[1].add(n);
        let h = self.h;
        let hh = V::<R>::splat(0.01 * h * h);
        let c0 = self.sound_speed;
        let (alpha_c, beta) = (V::<R>::splat(av.alpha * c0), V::<R>::splat(av.beta));
        let (h, half) = (V::<R>::splat(h), V::<R>::splat(0.5));
        let (pb, xc, vc, rho) = (
            &self.piola_b.e,
            &p.position[..],
            &p.velocity[..],
            &p.density[..],
        );
        debug_assert!(i0 + n <= rho.len());
        // SAFETY: rows `i0..i0 + N` are full blocks of rows below the
        // particle count, the length of every column and particle array
        // (checked by `lanes_fit`).
        let ((xix, xiy), (vix, viy), pbi, rho_i) = unsafe {
            (
                V::<R>::load_pairs_unchecked(xc, i0),
                V::<R>::load_pairs_unchecked(vc, i0),
                [
                    V::<R>::load_unchecked(&pb[0], i0),
                    V::<R>::load_unchecked(&pb[1], i0),
                    V::<R>::load_unchecked(&pb[2], i0),
                    V::<R>::load_unchecked(&pb[3], i0),
                ],
                V::<R>::load_unchecked(rho, i0),
            )
        };
        let z = V::<R>::zero();
        let (mut ax, mut ay, mut cx, mut cy) = (z, z, z, z);
        // Slot `s`'s stress term, added to `ax, ay`. Macros, not closures:
        // the closures were not inlined into the AVX2 build, whose lane
        // arithmetic they then called out of line (13 times slower).
        macro_rules! stress {
            ($s:expr) => {{
                let s = $s;
                // SAFETY: `s < len()`.
                let (j, gx, gy) = unsafe { rows.slot(s) };
                // SAFETY: every neighbour in the lane table is below the
                // particle count, the length of every column and of the
                // particle arrays (checked by `lanes_fit`).
                let pbj = unsafe {
                    [
                        j.load(&pb[0]),
                        j.load(&pb[1]),
                        j.load(&pb[2]),
                        j.load(&pb[3]),
                    ]
                };
                // (P_i B_iᵀ + P_j B_jᵀ) g added as `add_stress_term`
                // adds it: a.x + (a+b).yx g.y, then + (a+b).xx g.x, each
                // a fused multiply–add.
                ax = (pbi[0] + pbj[0]).mul_add(gx, (pbi[2] + pbj[2]).mul_add(gy, ax));
                ay = (pbi[1] + pbj[1]).mul_add(gx, (pbi[3] + pbj[3]).mul_add(gy, ay));
            }};
        }
        // Slot `s`'s viscosity term, added to `cx, cy`.
        macro_rules! viscosity {
            ($s:expr) => {{
                let s = $s;
                // SAFETY: `s < len()`.
                let (j, gx, gy) = unsafe { rows.slot(s) };
                // SAFETY: as above.
                let ((xjx, xjy), (vjx, vjy), rho_j) =
                    unsafe { (j.load_pairs(xc), j.load_pairs(vc), j.load(rho)) };
                let (x, y) = (xix - xjx, xiy - xjy);
                let (u, v) = (vix - vjx, viy - vjy);
                let rho_bar = half * (rho_i + rho_j);
                // `ArtificialViscosity::pi_fused`, term for term.
                let vx = u.mul_add(x, v * y);
                let q = x.mul_add(x, y * y) + hh;
                let hv = h * vx;
                let pi = hv * beta.mul_sub(hv, alpha_c * q) / (q * q * rho_bar);
                let sv = vx.zero_where_non_negative(pi) * rho_j;
                cx = gx.mul_add(sv, cx);
                cy = gy.mul_add(sv, cy);
            }};
        }
        if VISC && split {
            // Two loops, each sum in its own: with both in one, AVX2's 16
            // registers do not hold their operands, and the spills cost
            // more than reading the slots twice. The sums are separate, so
            // the results are the same.
            for s in 0..rows.len() {
                stress!(s);
            }
            for s in 0..rows.len() {
                viscosity!(s);
            }
        } else {
            for s in 0..rows.len() {
                stress!(s);
                if VISC {
                    viscosity!(s);
                }
            }
        }
        if VISC {
            ax = ax - cx * rho_i;
            ay = ay - cy * rho_i;
        }
        if self.damaged_row[i0..i0 + n].contains(&true) {
            // closure_of, lane by lane: `closure_pair` of every weakened
            // bond (the others, and the padding, have rest length zero and
            // add exact zeros: +0, to sums that start at +0 and so are
            // never -0; a slot where no lane has a weakened bond is
            // skipped), then `· (0.5 / m) · ρ`.
            let (mut kx, mut ky) = (z, z);
            let closing_margin = V::<R>::splat(1.0 + 1e-12);
            for (w, (&a, &b)) in weak[0].iter().zip(weak[1]).enumerate() {
                let mut bits = a | b;
                while bits != 0 {
                    let s = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    // The mask marks slots of these blocks only.
                    if s >= close.len() {
                        break;
                    }
                    // SAFETY: `s < len()`.
                    let (j, c, r0) = unsafe { close.slot(s) };
                    // SAFETY: as in the loop above.
                    let (xjx, xjy) = unsafe { j.load_pairs(xc) };
                    let (x, y) = (xix - xjx, xiy - xjy);
                    let r2 = x * x + y * y;
                    // Only a bond shorter than at rest adds a closure: a
                    // slot where no lane's can be (an open crack) adds
                    // exact zeros and is skipped before its square root
                    // and division. `r = √r2 < r0` (rounded) implies
                    // `r2 < r0² (1 + 2⁻⁵⁰)`; the margin of 1e-12 covers
                    // that and the rounding of the bound. (A rest length
                    // below 1e-154 m, whose square underflows, would be
                    // skipped: no lattice spacing is that small.)
                    if !r2.any_below(r0 * r0 * closing_margin) {
                        continue;
                    }
                    let r = r2.sqrt();
                    let f = c * (r0 - r) / (r0 * r);
                    let (fx, fy) = (r.where_below(r0, x * f, z), r.where_below(r0, y * f, z));
                    kx += z.where_below(r, fx, z);
                    ky += z.where_below(r, fy, z);
                }
            }
            // Only rows marked damaged at the last correction have a
            // closure (as in closure_of).
            let mut marked = [0.0; 8];
            for (m, &d) in marked.iter_mut().zip(&self.damaged_row[i0..i0 + n]) {
                *m = if d { 1.0 } else { 0.0 };
            }
            // SAFETY: as for the density; `marked` holds eight values.
            let (m, marked) = unsafe {
                (
                    V::<R>::load_unchecked(&p.mass, i0),
                    V::<R>::load_unchecked(&marked, 0),
                )
            };
            let scale = half / m;
            ax += z.where_below(marked, kx * scale * rho_i, z);
            ay += z.where_below(marked, ky * scale * rho_i, z);
        }
        let inv = V::<R>::splat(1.0) / rho_i;
        V::<R>::store_pairs(ax * inv, ay * inv, out);
    }
}

/// `m += a ⊗ g` (`[a g.x | a g.y]`), entry by entry with fused
/// multiply–adds: the deformation sums' pair term, as the lane passes add
/// it.
#[inline(always)]
fn add_outer(m: &mut DMat2, a: DVec2, g: DVec2) {
    m.x_axis = DVec2::new(a.x.mul_add(g.x, m.x_axis.x), a.y.mul_add(g.x, m.x_axis.y));
    m.y_axis = DVec2::new(a.x.mul_add(g.y, m.y_axis.x), a.y.mul_add(g.y, m.y_axis.y));
}

/// `a += q g`, the force sum's stress term (`q = P_i B_iᵀ + P_j B_jᵀ`, `g`
/// the pair's `V0_j f_ij ∇W`), as the lane passes add it: each component
/// first its `q.y_axis` term, then its `q.x_axis` term, each a fused
/// multiply–add.
#[inline(always)]
fn add_stress_term(a: &mut DVec2, q: DMat2, g: DVec2) {
    let x = q.x_axis.x.mul_add(g.x, q.y_axis.x.mul_add(g.y, a.x));
    let y = q.x_axis.y.mul_add(g.x, q.y_axis.y.mul_add(g.y, a.y));
    *a = DVec2::new(x, y);
}

/// The indices of the `true` entries of `flags`, in order, into `out`: a
/// block of 64 flags is OR-ed first (a loop the compiler vectorises) and
/// searched only where one is set, as few are.
fn set_indices(flags: &[bool], out: &mut Vec<usize>) {
    out.clear();
    for (c, block) in flags.chunks(64).enumerate() {
        if block.iter().fold(false, |any, &f| any | f) {
            let set = block.iter().enumerate().filter(|&(_, &f)| f);
            out.extend(set.map(|(r, _)| c * 64 + r));
        }
    }
}

/// The per-particle outputs of [`TotalLagrangianSolver::update_particles`]
/// for one chunk of rows.
struct UpdateOut<'a> {
    f: &'a mut [DMat2],
    piola_b: MatrixChunk<'a>,
    kappa: &'a mut [f64],
    damage: &'a mut [f64],
    dissipated: &'a mut [f64],
    changed: &'a mut [bool],
}

/// The deformation, damage and stress pass as a [`lanes::Rows`] kernel.
struct UpdateRows<'a, K, C, S, D> {
    solver: &'a TotalLagrangianSolver<K, C, S, D>,
    p: &'a Particles,
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw> lanes::Rows
    for UpdateRows<'_, K, C, S, D>
{
    type Out<'a> = UpdateOut<'a>;
    type Ret = (usize, bool);

    #[inline(always)]
    fn rows(&self, first: usize, out: UpdateOut<'_>, build: lanes::Build) -> (usize, bool) {
        if self.solver.beta > 0.0 {
            self.solver.update_rows::<true>(self.p, first, out, build)
        } else {
            self.solver.update_rows::<false>(self.p, first, out, build)
        }
    }
}

/// The per-pair arrays the correction update writes (or one row's part of
/// them).
struct PairWeights<S, V> {
    /// `V0_j f_ij` (m²).
    pair_volume: S,
    /// `V0_j f_ij ∇_i W` (m).
    grad_v: V,
    /// `V0_j f_ij B_iᵀ ∇_i W` (m).
    grad_cv: V,
    /// The closure terms (see `TotalLagrangianSolver::closure_pairs`).
    closure: V,
}

/// The force pass as a [`lanes::Rows`] kernel.
struct ForceRows<'a, K, C, S, D> {
    solver: &'a TotalLagrangianSolver<K, C, S, D>,
    p: &'a Particles,
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw> lanes::Rows
    for ForceRows<'_, K, C, S, D>
{
    type Out<'a> = &'a mut [DVec2];
    type Ret = ();

    #[inline(always)]
    fn rows(&self, first: usize, out: &mut [DVec2], build: lanes::Build) {
        self.solver.force_rows(self.p, first, out, build);
    }
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw> Formulation
    for TotalLagrangianSolver<K, C, S, D>
{
    type Saved = ();

    fn name(&self) -> &'static str {
        "total-lagrangian"
    }

    fn compute_rates(&mut self, p: &Particles) -> Result<()> {
        // The deformation follows from the positions alone, so it is
        // evaluated with the forces, at the positions they act on; only the
        // contact list is refreshed here.
        if let Some(c) = self.opts.contact_distance {
            self.search
                .search(&p.position, c * self.dx, &mut self.contacts)?;
        }
        Ok(())
    }

    fn advance(&mut self, _dt: f64, _p: &mut Particles) {}

    fn accelerations(&mut self, p: &Particles, acc: &mut [DVec2]) {
        self.update_correction(p);
        if self.build.wide() && !std::mem::take(&mut self.displacement_current) {
            self.displacement.copy_from(p);
        }
        if self.update_particles(p) > 0 {
            self.update_bonds();
        }
        let this = &*self;
        if this.opts.hourglass == 0.0 && this.opts.contact_distance.is_none() {
            lanes::for_each_chunk(acc, &ForceRows { solver: this, p }, this.build);
        } else {
            parallel::fill(acc, |i| this.force_row(p, i));
        }
    }

    fn lend_displacement_columns(&mut self) -> Option<DisplacementColumns> {
        // Only the lane passes read them.
        let empty = DisplacementColumns::new(self.reference.clone());
        (self.build.wide()).then(|| std::mem::replace(&mut self.displacement, empty))
    }

    fn return_displacement_columns(&mut self, columns: DisplacementColumns, current: bool) {
        self.displacement = columns;
        self.displacement_current = current && self.displacement.len() == self.reference.len();
    }

    fn damage(&self) -> Option<&DamageHistory> {
        D::ACTIVE.then_some(&self.history)
    }

    fn bonds(&self) -> Option<&PseudoSprings> {
        self.springs.as_ref()
    }

    fn checkpoint(&self) -> serde_json::Value {
        serde_json::json!({
            "formulation": "total-lagrangian",
            "history": self.history,
            "springs": self.springs,
        })
    }

    fn restore_checkpoint(&mut self, state: &serde_json::Value) -> Result<()> {
        let history: DamageHistory = super::from_checkpoint(state, "history")?;
        let springs: Option<PseudoSprings> = super::from_checkpoint(state, "springs")?;
        history.check_state(self.history.damage.len())?;
        super::check_springs_state(springs.as_ref(), self.springs.as_ref())?;
        self.history = history;
        self.springs = springs;
        self.stress = OnceLock::new();
        self.stale_all = true;
        self.stale_rows.clear();
        Ok(())
    }

    fn save(&self, _p: &Particles) {}

    fn restore(&mut self, _s: &(), _p: &mut Particles) {}

    fn stress(&self) -> &[SymTensor2] {
        self.stress.get_or_init(|| {
            let mut s = vec![SymTensor2::ZERO; self.f.len()];
            let damage = &self.history.damage;
            parallel::fill(&mut s, |i| {
                self.cauchy_of(self.f[i], if D::ACTIVE { damage[i] } else { 0.0 })
            });
            s
        })
    }

    fn stress_is_finite(&self) -> Option<bool> {
        Some(self.stress_finite)
    }

    fn strain(&self, _p: &Particles) -> Vec<SymTensor2> {
        self.f.iter().map(|f| self.strain_of(*f)).collect()
    }

    fn strain_energy(&self, p: &Particles) -> f64 {
        let strain = self.strain(p);
        parallel::sum_of(p.len(), |i| {
            p.volume[i] * self.material.energy_density(&strain[i])
        })
    }

    fn stiffness_action(&mut self, p: &Particles, u: &[DVec2], acc: &mut [DVec2]) {
        let n = p.len();
        let mut f = vec![DMat2::IDENTITY; n];
        let mut piola_b = vec![DMat2::ZERO; n];
        let this = &*self;
        parallel::fill2(&mut f, &mut piola_b, |i, fi, pbi| {
            let grad = this.ref_gradient(u, i);
            *fi = DMat2::IDENTITY + grad;
            let eps = SymTensor2::from_mat2_sym(grad, 0.0);
            *pbi = this.material.stress(&eps).to_mat2() * this.b[i].transpose();
        });
        let x: Vec<DVec2> = (0..n).map(|i| this.reference[i] + u[i]).collect();
        parallel::fill(acc, |i| {
            this.force_of(&x, |j| piola_b[j], &f, i, |_, _| ()) * (1.0 / p.density[i])
        });
    }

    fn smoothing_length(&self) -> f64 {
        self.h
    }

    fn wave_speed(&self) -> f64 {
        self.material.p_wave_speed()
    }

    fn viscosity(&self) -> Option<ArtificialViscosity> {
        self.opts.viscosity
    }

    fn stiffness_damping(&self) -> f64 {
        self.beta
    }

    fn set_stiffness_damping(&mut self, beta: f64) {
        self.beta = beta;
    }

    fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw>
    TotalLagrangianSolver<K, C, S, D>
{
    /// `Σ_j V0_j (u_j - u_i) ⊗ B_iᵀ ∇W_ij` with `u = x - X`: `F - I`
    /// without the round-off of subtracting nearly equal positions twice.
    #[inline]
    fn ref_gradient_displacement(&self, p: &Particles, i: usize) -> DMat2 {
        let mut m = DMat2::ZERO;
        let nl = &self.neighbours;
        let ui = p.position[i] - self.reference[i];
        for k in nl.offsets[i]..nl.offsets[i + 1] {
            let j = nl.indices[k] as usize;
            let uj = p.position[j] - self.reference[j];
            add_outer(&mut m, uj - ui, self.grad_cv[k]);
        }
        m
    }

    /// [`Self::ref_gradient_displacement`] and the velocity gradient
    /// `Σ_j V0_j (v_j - v_i) ⊗ B_iᵀ ∇W_ij` in one pass over the pairs.
    #[inline]
    fn displacement_and_velocity_gradients(&self, p: &Particles, i: usize) -> (DMat2, DMat2) {
        let (mut m, mut mv) = (DMat2::ZERO, DMat2::ZERO);
        let nl = &self.neighbours;
        let ui = p.position[i] - self.reference[i];
        let vi = p.velocity[i];
        for k in nl.offsets[i]..nl.offsets[i + 1] {
            let j = nl.indices[k] as usize;
            let uj = p.position[j] - self.reference[j];
            let gv = self.grad_cv[k];
            add_outer(&mut m, uj - ui, gv);
            add_outer(&mut mv, p.velocity[j] - vi, gv);
        }
        (m, mv)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_block::{concrete_block, concrete_parts};
    use super::*;
    use crate::damage::{FractureMaterial, Kurumatani, NoDamage};
    use crate::kernel::CubicSpline;
    use crate::material::LinearElastic;
    use crate::neighbour::CellGrid;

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
        let law = Kurumatani::new(FractureMaterial::koyna_concrete())
            .unwrap()
            .with_band_width(dx)
            .unwrap();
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
        for (ratio, beta, spec, can_damage) in [
            (0.9, 3e-4, svk(), None),
            (1.3, 3e-4, svk(), None),
            (0.9, 0.0, svk(), None),
            (0.9, 3e-4, small.clone(), None),
            (1.3, 0.0, small, Some(some)),
        ] {
            let (mut s, p) = solver_with(ratio, beta, spec, can_damage);
            s.build = build;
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
                let (g, mut g_dot) = s.displacement_and_velocity_gradients(&p, i);
                if beta == 0.0 {
                    g_dot = DMat2::ZERO;
                }
                let f = DMat2::IDENTITY + g;
                // The damage update, particle by particle, from the history
                // before the pass.
                let (mut k, mut d, mut w) =
                    (before.kappa[i], before.damage[i], before.dissipated[i]);
                if s.can_damage.as_ref().is_none_or(|c| c[i]) {
                    let (law, m) = (&s.law, &s.material);
                    advance_particle(law, m, &s.strain_of(f), p.volume[i], &mut k, &mut d, &mut w);
                }
                let h = &s.history;
                assert_eq!(
                    [h.kappa[i], h.damage[i], h.dissipated[i]].map(f64::to_bits),
                    [k, d, w].map(f64::to_bits),
                    "damage of particle {i}"
                );
                let pk = s.piola_of(f, &s.strain_of(f), g_dot, s.history.damage[i]);
                let bits = |m: DMat2| m.to_cols_array().map(f64::to_bits);
                assert_eq!(bits(s.f[i]), bits(f), "F of particle {i}");
                assert_eq!(
                    bits(s.piola_b.get(i)),
                    bits(pk * s.b[i].transpose()),
                    "P of particle {i}"
                );
            }
            let rows: Vec<DVec2> = (0..p.len()).map(|i| s.force_row(&p, i)).collect();
            assert!(rows.iter().any(|a| a.length() > 0.0));
            // The pre-crack's faces are pressed together in places (a
            // closure to compute) and pulled apart in others (slots the
            // lane pass skips).
            let closing = |i: usize| s.closure_of(&p, i) != DVec2::ZERO;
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
}
