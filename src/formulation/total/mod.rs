//! Total-Lagrangian SPH: kernel and neighbours fixed in the reference
//! configuration (SPHinXsys, LAMMPS TLSPH), with Ganzenmüller hourglass
//! control.

use super::lane_rows::{LaneRows, Neighbours, Row};
#[cfg(target_arch = "x86_64")]
use super::lane_width::{Octets, Quads};
use super::lanes::{self, LaneTable, LaneVectors, SlotMask};
use super::updated::{invert_or_identity, outer};
use super::{
    build_bonds, ArtificialViscosity, Diagnostics, DisplacementColumns, Forces, FormulationSpec,
    SolverParts, StateIo,
};
use crate::bonds::{BondStore, PseudoSprings};
use crate::columns::{MatrixChunk, MatrixColumns};
use crate::damage::history::grow_damage;
use crate::damage::{DamageHistory, DamageLaw, StressSplit};
use crate::error::{Error, Result};
use crate::kernel::Kernel;
use crate::material::Constitutive;
use crate::neighbour::{NeighbourList, NeighbourSearch};
use crate::parallel::{self, SharedSlice};
use crate::particles::Particles;
use crate::simd::{LaneMat2, Lanes};
use crate::tensor::SymTensor2;
use glam::{DMat2, DVec2};
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;
use std::sync::{Arc, OnceLock};

mod correction;
mod deformation;
mod force;
#[cfg(test)]
mod tests;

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

/// Options of the total-Lagrangian formulation; `BS` is the bond store a
/// damaging run uses ([`PseudoSprings`] unless set with
/// [`TotalLagrangian::with_bond_store`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TotalLagrangian<BS = PseudoSprings> {
    /// Strain measure and stress.
    pub strain: StrainMeasure,
    /// Hourglass-control coefficient `C_hg` (dimensionless; 0 turns it off).
    pub hourglass: f64,
    /// Monaghan artificial viscosity on the reference pairs (`None`: off).
    pub viscosity: Option<ArtificialViscosity>,
    /// Penalty contact between particles that are not reference neighbours
    /// and come closer than `contact_distance · dx` (`None`: no contact).
    pub contact_distance: Option<f64>,
    /// The bond store's type.
    #[serde(skip)]
    bond_store: PhantomData<fn() -> BS>,
}

impl TotalLagrangian<PseudoSprings> {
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
            bond_store: PhantomData,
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
}

impl<BS: BondStore> TotalLagrangian<BS> {
    /// The same options with bonds of type `B2` (a [`BondStore`] of the
    /// user's) instead.
    pub fn with_bond_store<B2: BondStore>(self) -> TotalLagrangian<B2> {
        TotalLagrangian {
            strain: self.strain,
            hourglass: self.hourglass,
            viscosity: self.viscosity,
            contact_distance: self.contact_distance,
            bond_store: PhantomData,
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

impl<BS: BondStore> FormulationSpec for TotalLagrangian<BS> {
    type Solver<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw> =
        TotalLagrangianSolver<K, C, S, D, BS>;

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
pub struct TotalLagrangianSolver<K, C, S, D, BS = PseudoSprings> {
    opts: TotalLagrangian<BS>,
    law: D,
    /// The step (s) the next force evaluation advances a rate law's damage
    /// by: set by `advance`, spent by `accelerations`.
    damage_dt: f64,
    /// How damage degrades the stress.
    split: StressSplit,
    /// Whether the bond factors follow the bonds' stretch (the `Tensile`
    /// rule, with a damage law): read at every force evaluation.
    reads_stretch: bool,
    history: DamageHistory,
    /// The rubble's slip strain of each particle (deviatoric; zero unless
    /// the split is [`StressSplit::Frictional`], and then only where
    /// damaged).
    slip: Vec<SymTensor2>,
    can_damage: Option<Vec<bool>>,
    /// Per block of the lane table: whether a particle of it may be
    /// damaged (`None`: all may), so that the four-lane update skips the
    /// damage test of blocks that cannot crack (a foundation of elastic
    /// rock).
    block_can_damage: Option<Vec<bool>>,
    springs: Option<BS>,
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
    /// Hourglass control and contact per particle (N/m³ per unit
    /// thickness), computed before the force pass where either is on.
    extra_force: Vec<DVec2>,
    /// Whether `extra_force` is computed and added.
    has_extra_force: bool,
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

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore>
    TotalLagrangianSolver<K, C, S, D, BS>
{
    fn new(
        opts: TotalLagrangian<BS>,
        parts: SolverParts<K, C, S, D>,
        p: &Particles,
    ) -> Result<Self> {
        let n = p.len();
        let law = parts
            .damage
            .for_particles(&p.volume, parts.can_damage.as_deref())?;
        let has_extra_force = opts.hourglass > 0.0 || opts.contact_distance.is_some();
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
            history: DamageHistory::for_law(&law, n),
            slip: vec![SymTensor2::ZERO; n],
            can_damage: parts.can_damage.clone(),
            block_can_damage,
            law,
            damage_dt: 0.0,
            split: parts.stress_split,
            reads_stretch: D::ACTIVE && parts.bond_rule.reads_stretch(),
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
            has_extra_force,
            extra_force: Vec::new(),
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

    /// Elastic stress for deformation gradient `f`, damage `damage` and
    /// the rubble's slip `slip` (not moved), damping excluded: the Cauchy
    /// stress `σ = (1 - D) C : ε` for small strain, the second
    /// Piola–Kirchhoff stress `S = (1 - D) C : E` for Green–Lagrange (Pa),
    /// degraded as the stress split says.
    #[inline]
    fn elastic_stress(&self, strain: &SymTensor2, damage: f64, mut slip: SymTensor2) -> SymTensor2 {
        if D::ACTIVE {
            (self.split)
                .sliding_stress(&self.material, strain, damage, &mut slip)
                .0
        } else {
            self.material.stress(strain)
        }
    }

    /// Cauchy stress (Pa) of particle `i` for deformation gradient `f`,
    /// damping excluded: `σ = F S Fᵀ / J` for Green–Lagrange.
    #[inline]
    fn cauchy_of(&self, i: usize, f: DMat2) -> SymTensor2 {
        let damage = if D::ACTIVE {
            self.history.damage[i]
        } else {
            0.0
        };
        let mut strain = self.strain_of(f);
        let green = matches!(self.opts.strain, StrainMeasure::GreenLagrange);
        if green && damage != 0.0 && self.split.by_parts() {
            strain = deformation::split_strain(f.determinant(), &strain);
        }
        let s = self.elastic_stress(&strain, damage, self.slip[i]);
        match self.opts.strain {
            StrainMeasure::Small => s,
            StrainMeasure::GreenLagrange => {
                let j = f.determinant();
                let sig = f * s.to_mat2() * f.transpose() * (1.0 / j);
                SymTensor2::from_mat2_sym(sig, s.zz / j)
            }
        }
    }
}

/// Checks a rubble slip read from a checkpoint: one finite entry per
/// particle (`n` of them).
fn check_slip(slip: &[SymTensor2], n: usize) -> Result<()> {
    let bad = |what: String| {
        Err(crate::error::Error::IncompatibleParts(format!(
            "the checkpoint's rubble slip {what}"
        )))
    };
    if slip.len() != n {
        return bad(format!("has {} entries for {n} particles", slip.len()));
    }
    match slip.iter().position(|e| !e.is_finite()) {
        Some(i) => bad(format!("is not finite at particle {i}: {:?}", slip[i])),
        None => Ok(()),
    }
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
    slip: &'a mut [SymTensor2],
    changed: &'a mut [bool],
}

/// The deformation, damage and stress pass as a [`lanes::Rows`] kernel.
struct UpdateRows<'a, K, C, S, D, BS> {
    solver: &'a TotalLagrangianSolver<K, C, S, D, BS>,
    p: &'a Particles,
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore> lanes::Rows
    for UpdateRows<'_, K, C, S, D, BS>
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
struct ForceRows<'a, K, C, S, D, BS> {
    solver: &'a TotalLagrangianSolver<K, C, S, D, BS>,
    input: force::ForceInput<'a>,
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore> lanes::Rows
    for ForceRows<'_, K, C, S, D, BS>
{
    type Out<'a> = &'a mut [DVec2];
    type Ret = ();

    #[inline(always)]
    fn rows(&self, first: usize, out: &mut [DVec2], build: lanes::Build) {
        self.solver.force_rows(&self.input, first, out, build);
    }
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore> Forces
    for TotalLagrangianSolver<K, C, S, D, BS>
{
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

    fn advance(&mut self, dt: f64, _p: &mut Particles) {
        // The deformation is evaluated with the forces; a rate law's damage
        // advances there by this step.
        self.damage_dt = dt;
    }

    fn accelerations(&mut self, p: &Particles, acc: &mut [DVec2]) {
        self.update_correction(p);
        if !std::mem::take(&mut self.displacement_current) {
            self.displacement.copy_from(p);
        }
        let changed = self.update_particles(p);
        // A second evaluation without a step between adds no rate damage.
        self.damage_dt = 0.0;
        if changed > 0 || self.reads_stretch {
            self.update_bonds(p);
        }
        if self.has_extra_force {
            let mut extra = std::mem::take(&mut self.extra_force);
            extra.resize(p.len(), DVec2::ZERO);
            let this = &*self;
            parallel::fill(&mut extra, |i| {
                this.extra_force_of(&p.position, &this.f, &p.volume, i, true)
            });
            self.extra_force = extra;
        }
        self.force_pass(self.force_input(p), acc);
    }

    fn lend_displacement_columns(&mut self) -> Option<DisplacementColumns> {
        let empty = DisplacementColumns::new(self.reference.clone());
        Some(std::mem::replace(&mut self.displacement, empty))
    }

    fn return_displacement_columns(&mut self, columns: DisplacementColumns, current: bool) {
        self.displacement = columns;
        self.displacement_current = current && self.displacement.len() == self.reference.len();
    }

    fn stiffness_action(&mut self, p: &Particles, u: &[DVec2], acc: &mut [DVec2]) {
        // The force pass at positions `X + u`, at rest, with the small-strain
        // stress of `u` and the hourglass control (no viscosity, closure or
        // contact).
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
        let piola_b = MatrixColumns::from_matrices(&piola_b);
        let extra: Vec<DVec2> = match this.opts.hourglass > 0.0 {
            true => (0..n)
                .map(|i| this.extra_force_of(&x, &f, &p.volume, i, false))
                .collect(),
            false => Vec::new(),
        };
        let (rest, intact) = (vec![DVec2::ZERO; n], vec![false; n]);
        let input = force::ForceInput {
            piola_b: &piola_b,
            x: &x,
            v: &rest,
            rho: &p.density,
            mass: &p.mass,
            damaged: &intact,
            viscosity: None,
            extra: (!extra.is_empty()).then_some(&extra[..]),
        };
        this.force_pass(input, acc);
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

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore> StateIo
    for TotalLagrangianSolver<K, C, S, D, BS>
{
    type Saved = ();

    fn checkpoint(&self) -> serde_json::Value {
        let mut state = serde_json::json!({
            "formulation": "total-lagrangian",
            "history": self.history,
            "springs": self.springs,
        });
        if self.split.friction().is_some() {
            state["slip"] = serde_json::json!(self.slip);
        }
        state
    }

    fn restore_checkpoint(&mut self, state: &serde_json::Value) -> Result<()> {
        let history: DamageHistory = super::from_checkpoint(state, "history")?;
        let springs: Option<BS> = super::from_checkpoint(state, "springs")?;
        history.check_state(self.history.damage.len())?;
        super::check_springs_state(springs.as_ref(), self.springs.as_ref())?;
        let slip = if self.split.friction().is_some() {
            let slip: Vec<SymTensor2> = super::from_checkpoint(state, "slip")?;
            check_slip(&slip, self.slip.len())?;
            slip
        } else {
            vec![SymTensor2::ZERO; self.slip.len()]
        };
        self.history = history;
        self.springs = springs;
        self.slip = slip;
        self.stress = OnceLock::new();
        self.stale_all = true;
        self.stale_rows.clear();
        Ok(())
    }

    fn save(&self, _p: &Particles) {}

    fn restore(&mut self, _s: &(), _p: &mut Particles) {}
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore> Diagnostics
    for TotalLagrangianSolver<K, C, S, D, BS>
{
    type Bonds = BS;

    fn name(&self) -> &'static str {
        "total-lagrangian"
    }

    fn damage(&self) -> Option<&DamageHistory> {
        D::ACTIVE.then_some(&self.history)
    }

    fn bonds(&self) -> Option<&BS> {
        self.springs.as_ref()
    }

    fn kernel_corrections(&self) -> Option<&[DMat2]> {
        Some(&self.b)
    }

    fn stress(&self) -> &[SymTensor2] {
        self.stress.get_or_init(|| {
            let mut s = vec![SymTensor2::ZERO; self.f.len()];
            parallel::fill(&mut s, |i| self.cauchy_of(i, self.f[i]));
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
}
