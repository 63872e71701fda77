//! Updated-Lagrangian SPH: the seed paper's equations (4)–(6).

use super::lanes;
use super::{
    build_bonds, closure_acceleration, ArtificialStress, ArtificialViscosity, Diagnostics, Forces,
    FormulationSpec, SolverParts, StateIo,
};
use crate::bonds::{BondStore, PseudoSprings};
use crate::damage::{DamageHistory, DamageLaw, StressSplit};
use crate::error::{Error, Result};
use crate::kernel::Kernel;
use crate::material::{
    jaumann_rate, spin_rate, Constitutive, EquationOfState, LinearEos, PlaneCondition,
};
use crate::neighbour::{NeighbourList, NeighbourSearch};
use crate::parallel;
use crate::particles::Particles;
use crate::tensor::SymTensor2;
use glam::{DMat2, DVec2};
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;
use std::ops::Range;
use std::sync::OnceLock;

mod evolution;
mod force;
mod pairs;
#[cfg(test)]
mod tests;

/// Default Verlet skin, a fraction of the support radius.
pub const DEFAULT_SKIN: f64 = 0.2;

/// How the updated-Lagrangian formulation gets its stress.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum UlStress {
    /// Integrate the total small strain from the strain rate (with Jaumann
    /// terms for rotation) and apply Hooke's law `σ = C : ε`. This is what a
    /// damaged stress `σ = (1 - D) C : ε` needs.
    TotalStrain,
    /// Pressure from the equation of state (by default the linear
    /// `p = c0² (ρ - ρ0)` of the material's bulk modulus) plus a
    /// hypoelastic deviator `dS/dt = 2G (ε̇ - ⅓ tr ε̇ I) + S Ωᵀ + Ω S`
    /// (Libersky–Petschek; Gray, Monaghan & Swift 2001). Plane strain only.
    EosDeviator,
}

/// Options of the updated-Lagrangian formulation, with the equation of
/// state `E` that [`UlStress::EosDeviator`] takes its pressure from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UpdatedLagrangian<E = LinearEos, BS = PseudoSprings> {
    /// Stress model.
    pub stress: UlStress,
    /// Monaghan artificial viscosity (`None`: off).
    pub viscosity: Option<ArtificialViscosity>,
    /// Artificial stress against the tensile instability (`None`: off).
    pub artificial_stress: Option<ArtificialStress>,
    /// Kernel-gradient correction (Randles–Libersky / Bonet–Lok) in the
    /// velocity gradient and the stress divergence.
    pub kernel_correction: bool,
    /// XSPH position smoothing factor `ε` (`None`: off; 0.5 is usual).
    pub xsph: Option<f64>,
    /// Evolve the specific internal energy (only when a model reads it).
    pub energy_equation: bool,
    /// Verlet skin as a fraction of the kernel support radius: neighbours
    /// are searched within `(1 + skin)` times the support and searched again
    /// only once two particles may have come closer by the skin since the
    /// last search: when the box that holds every particle's displacement
    /// since then has a diagonal as long as the skin (a body that moves as
    /// a whole, or a cantilever that swings from a fixed root, spans a box
    /// narrower than twice its largest displacement). Pairs beyond the
    /// support add exact zeros, and each row keeps its pairs in ascending
    /// order, so the results are those of a search every step, to the bit;
    /// 0 searches every step.
    pub neighbour_skin: f64,
    /// The equation of state of [`UlStress::EosDeviator`] (`None`: the
    /// one [`EquationOfState::of_material`] makes from the constitutive
    /// model's bulk modulus and density, for [`LinearEos`] the linear
    /// `p = (K/ρ0)(ρ - ρ0)`). Its reference density must be the
    /// material's. The artificial viscosity uses its sound speed at the
    /// reference density.
    pub equation_of_state: Option<E>,
    /// The bond store's type (see [`UpdatedLagrangian::with_bond_store`]).
    #[serde(skip)]
    bond_store: PhantomData<fn() -> BS>,
}

impl UpdatedLagrangian<LinearEos, PseudoSprings> {
    /// The seed paper's scheme: total strain with Hooke's law, Monaghan
    /// viscosity `η1 = 1, η2 = 2`, artificial stress `ε = 0.3, n = 4`, no
    /// kernel correction, no XSPH.
    pub fn seed() -> Self {
        Self {
            stress: UlStress::TotalStrain,
            viscosity: Some(ArtificialViscosity::seed()),
            artificial_stress: Some(ArtificialStress::default()),
            kernel_correction: false,
            xsph: None,
            energy_equation: false,
            neighbour_skin: DEFAULT_SKIN,
            equation_of_state: None,
            bond_store: PhantomData,
        }
    }

    /// The scheme of PySPH's elastic-solids example (Gray, Monaghan & Swift
    /// 2001): equation of state plus hypoelastic deviator, viscosity
    /// `α = β = 1`, artificial stress `ε = 0.3`, XSPH `ε = 0.5`.
    pub fn gray() -> Self {
        Self {
            stress: UlStress::EosDeviator,
            viscosity: Some(ArtificialViscosity {
                alpha: 1.0,
                beta: 1.0,
            }),
            artificial_stress: Some(ArtificialStress::default()),
            kernel_correction: false,
            xsph: Some(0.5),
            energy_equation: false,
            neighbour_skin: DEFAULT_SKIN,
            equation_of_state: None,
            bond_store: PhantomData,
        }
    }
}

impl<E: EquationOfState, BS: BondStore> UpdatedLagrangian<E, BS> {
    /// The same options with the pressure of `eos` (used by
    /// [`UlStress::EosDeviator`]).
    pub fn with_equation_of_state<E2: EquationOfState>(self, eos: E2) -> UpdatedLagrangian<E2, BS> {
        self.retyped(Some(eos))
    }

    /// The same options with bonds of type `B2` (a [`BondStore`] of the
    /// user's) instead of [`PseudoSprings`].
    pub fn with_bond_store<B2: BondStore>(mut self) -> UpdatedLagrangian<E, B2> {
        let eos = self.equation_of_state.take();
        self.retyped(eos)
    }

    /// The same options with another equation of state and bond store type.
    fn retyped<E2, B2>(self, equation_of_state: Option<E2>) -> UpdatedLagrangian<E2, B2> {
        UpdatedLagrangian {
            stress: self.stress,
            viscosity: self.viscosity,
            artificial_stress: self.artificial_stress,
            kernel_correction: self.kernel_correction,
            xsph: self.xsph,
            energy_equation: self.energy_equation,
            neighbour_skin: self.neighbour_skin,
            equation_of_state,
            bond_store: PhantomData,
        }
    }

    /// The same options without artificial stress.
    pub fn without_artificial_stress(mut self) -> Self {
        self.artificial_stress = None;
        self
    }

    /// The same options with kernel-gradient correction.
    pub fn with_kernel_correction(mut self) -> Self {
        self.kernel_correction = true;
        self
    }
}

impl<E: EquationOfState, BS: BondStore> FormulationSpec for UpdatedLagrangian<E, BS> {
    type Solver<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw> =
        UpdatedLagrangianSolver<K, C, S, D, E, BS>;

    fn into_solver<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw>(
        self,
        parts: SolverParts<K, C, S, D>,
        particles: &Particles,
    ) -> Result<Self::Solver<K, C, S, D>> {
        if parts.stress_split.friction().is_some() {
            return Err(Error::IncompatibleParts(
                "the frictional stress split measures the rubble's slip from the reference \
                 configuration: use the total-Lagrangian formulation"
                    .into(),
            ));
        }
        if D::ACTIVE && self.stress == UlStress::EosDeviator {
            return Err(Error::IncompatibleParts(
                "damage needs the total-strain stress (UlStress::TotalStrain): a rate-form \
                 deviator cannot unload along the secant"
                    .into(),
            ));
        }
        if let Some(v) = &self.viscosity {
            v.validate()?;
        }
        if let Some(a) = &self.artificial_stress {
            a.validate()?;
        }
        if let Some(e) = self.xsph {
            if !(e.is_finite() && (0.0..=1.0).contains(&e)) {
                return Err(Error::invalid("xsph", e, "must lie in [0, 1]"));
            }
        }
        if !(self.neighbour_skin.is_finite() && (0.0..=1.0).contains(&self.neighbour_skin)) {
            return Err(Error::invalid(
                "neighbour_skin",
                self.neighbour_skin,
                "must lie in [0, 1] (a fraction of the support radius)",
            ));
        }
        if self.stress == UlStress::EosDeviator && parts.material.plane() == PlaneCondition::Stress
        {
            return Err(Error::IncompatibleParts(
                "the equation-of-state stress (UlStress::EosDeviator) is a plane-strain model; \
                 use UlStress::TotalStrain for plane stress"
                    .into(),
            ));
        }
        UpdatedLagrangianSolver::new(self, parts, particles)
    }
}

/// The updated-Lagrangian solver for one kernel, material, search and
/// damage law. With damage (or pre-cut cracks) the neighbours are the
/// pseudo-springs of the initial configuration, never searched again.
#[derive(Debug, Clone)]
pub struct UpdatedLagrangianSolver<K, C, S, D, E = LinearEos, BS = PseudoSprings> {
    opts: UpdatedLagrangian<E, BS>,
    /// The equation of state of [`UlStress::EosDeviator`].
    eos: E,
    law: D,
    /// The step (s) the next force evaluation advances a rate law's damage
    /// by: set by `advance`, spent by `accelerations`.
    damage_dt: f64,
    /// How damage degrades the stress: [`StressSplit::Spectral`] and
    /// [`StressSplit::VolumetricDeviatoric`] degrade it by parts;
    /// [`StressSplit::Isotropic`] leaves the stress whole (the bond
    /// factors carry the damage).
    split: StressSplit,
    /// Whether the bond factors follow the bonds' stretch (the `Tensile`
    /// rule, with a damage law).
    reads_stretch: bool,
    history: DamageHistory,
    can_damage: Option<Vec<bool>>,
    springs: Option<BS>,
    dx: f64,
    kernel: K,
    material: C,
    search: S,
    h: f64,
    inv_w_dx: f64,
    /// Current particle volumes `m / ρ` (m²), refreshed with the rates.
    volume: Vec<f64>,
    beta: f64,
    rho0: f64,
    c0: f64,
    /// The pairs, row by row: with bonds the bond list; without, the rows
    /// of `verlet`, each filled from the front with its pairs inside the
    /// kernel support (see `row_end`).
    neighbours: NeighbourList,
    /// Where each row's pairs end in `neighbours` (row `i` is
    /// `neighbours.offsets[i]..row_end[i]`).
    row_end: Vec<usize>,
    /// `neighbours` as a plain list of the pairs inside the support, built
    /// when first asked for after a step.
    compact: OnceLock<NeighbourList>,
    /// Without bonds: the list searched with the Verlet skin, from which
    /// `neighbours` (the pairs inside the kernel support) is taken each step.
    verlet: NeighbourList,
    /// Whether `verlet` was searched since `neighbours` last took its rows.
    verlet_fresh: bool,
    /// Positions at the last neighbour search.
    searched_at: Vec<DVec2>,
    /// `∇_i W_ij` per neighbour pair (CSR order), at the positions of the
    /// last `compute_rates`.
    pair_grad: Vec<DVec2>,
    /// `W_ij` per neighbour pair.
    pair_w: Vec<f64>,
    /// Total strain (TotalStrain) or deviatoric stress (EosDeviator).
    state: Vec<SymTensor2>,
    state_rate: Vec<SymTensor2>,
    energy: Vec<f64>,
    energy_rate: Vec<f64>,
    density_rate: Vec<f64>,
    grad_v: Vec<DMat2>,
    correction: Vec<DMat2>,
    xsph: Vec<DVec2>,
    stress: Vec<SymTensor2>,
    stress_total: Vec<SymTensor2>,
    art: Vec<SymTensor2>,
    /// The build the lane passes run in, chosen when the solver is made.
    build: lanes::Build,
}

/// Saved internal state of the updated-Lagrangian solver.
#[derive(Debug, Clone)]
pub struct UlSaved {
    state: Vec<SymTensor2>,
    energy: Vec<f64>,
    density: Vec<f64>,
}

impl<
        K: Kernel,
        C: Constitutive,
        S: NeighbourSearch,
        D: DamageLaw,
        E: EquationOfState,
        BS: BondStore,
    > UpdatedLagrangianSolver<K, C, S, D, E, BS>
{
    fn new(
        opts: UpdatedLagrangian<E, BS>,
        mut parts: SolverParts<K, C, S, D>,
        p: &Particles,
    ) -> Result<Self> {
        let n = p.len();
        let law = parts
            .damage
            .for_particles(&p.volume, parts.can_damage.as_deref())?;
        let h = parts.kernel.smoothing_length();
        let rho0 = parts.material.density();
        let eos = match &opts.equation_of_state {
            Some(eos) => *eos,
            None => E::of_material(parts.material.bulk_modulus(), rho0)?,
        };
        let eos_rho0 = eos.reference_density();
        if (eos_rho0 - rho0).abs() > 1e-12 * rho0 {
            return Err(Error::IncompatibleParts(format!(
                "the equation of state's reference density {eos_rho0} kg/m³ is not the \
                 material's {rho0} kg/m³"
            )));
        }
        let c0 = eos.sound_speed(rho0);
        if !(c0.is_finite() && c0 > 0.0) {
            return Err(Error::invalid(
                "equation_of_state.sound_speed",
                c0,
                "must be finite and positive at the reference density",
            ));
        }
        let springs = if D::ACTIVE || !parts.pre_cracks.is_empty() {
            let mut list = NeighbourList::default();
            let radius = parts.kernel.support_radius();
            parts.search.search(&p.position, radius, &mut list)?;
            lanes::check_list(&list, n)?;
            Some(build_bonds(
                parts.bond_rule,
                parts.critical_damage,
                &parts.pre_cracks,
                &list,
                &p.position,
            )?)
        } else {
            None
        };
        let mut s = Self {
            history: DamageHistory::for_law(&law, n),
            can_damage: parts.can_damage.clone(),
            law,
            damage_dt: 0.0,
            split: parts.stress_split,
            reads_stretch: D::ACTIVE && parts.bond_rule.reads_stretch(),
            springs,
            dx: parts.dx,
            inv_w_dx: 1.0 / parts.kernel.value(parts.dx),
            volume: p.mass.iter().zip(&p.density).map(|(m, r)| m / r).collect(),
            kernel: parts.kernel,
            rho0,
            c0,
            eos,
            material: parts.material,
            search: parts.search,
            h,
            beta: parts.stiffness_damping,
            opts,
            neighbours: NeighbourList::default(),
            row_end: Vec::new(),
            compact: OnceLock::new(),
            verlet: NeighbourList::default(),
            verlet_fresh: true,
            searched_at: p.position.clone(),
            pair_grad: Vec::new(),
            pair_w: Vec::new(),
            state: vec![SymTensor2::ZERO; n],
            state_rate: vec![SymTensor2::ZERO; n],
            energy: vec![0.0; n],
            energy_rate: vec![0.0; n],
            density_rate: vec![0.0; n],
            grad_v: vec![DMat2::ZERO; n],
            correction: vec![DMat2::IDENTITY; n],
            xsph: vec![DVec2::ZERO; n],
            stress: vec![SymTensor2::ZERO; n],
            stress_total: vec![SymTensor2::ZERO; n],
            art: vec![SymTensor2::ZERO; n],
            build: lanes::Build::detect(),
        };
        match &s.springs {
            Some(springs) => {
                s.neighbours = springs.bonds().clone();
                s.row_end = s.neighbours.offsets[1..].to_vec();
            }
            None => {
                s.search
                    .search(&p.position, s.search_radius(), &mut s.verlet)?;
                lanes::check_list(&s.verlet, n)?;
            }
        }
        s.update_pairs(p);
        s.update_correction(p);
        Ok(s)
    }

    /// Interaction factor of pair `c` (1 without bonds).
    #[inline]
    fn weight(&self, c: usize) -> f64 {
        match &self.springs {
            Some(s) => s.factor(c),
            None => 1.0,
        }
    }

    fn search_radius(&self) -> f64 {
        self.kernel.support_radius() * (1.0 + self.opts.neighbour_skin)
    }

    fn update_correction(&mut self, p: &Particles) {
        if !self.opts.kernel_correction {
            return;
        }
        let mut correction = std::mem::take(&mut self.correction);
        let (nl, pg) = (&self.neighbours, &self.pair_grad);
        parallel::fill(&mut correction, |i| {
            let xi = p.position[i];
            let mut m = DMat2::ZERO;
            for c in self.row(i) {
                let j = nl.indices[c] as usize;
                m += outer(p.position[j] - xi, pg[c]) * (p.mass[j] / p.density[j] * self.weight(c));
            }
            invert_or_identity(m)
        });
        self.correction = correction;
    }

    /// Cauchy stress (Pa) of particle `i`'s internal state at density
    /// `rho`: with the spectral split, its tensile part degraded by the
    /// particle's damage.
    #[inline]
    fn elastic_stress(&self, i: usize, rho: f64) -> SymTensor2 {
        let state = &self.state[i];
        match self.opts.stress {
            UlStress::TotalStrain if self.split_by_parts() => {
                self.split
                    .stress(&self.material, state, self.history.damage[i])
            }
            UlStress::TotalStrain => self.material.stress(state),
            UlStress::EosDeviator => *state - SymTensor2::IDENTITY * self.eos.pressure(rho),
        }
    }

    /// The stiffness-proportional damping stress (Pa) of particle `i` per
    /// unit `β`: `C : sym(L)`, split as the elastic stress where the split
    /// is spectral.
    #[inline]
    fn damping_stress(&self, i: usize) -> SymTensor2 {
        let rate = SymTensor2::from_mat2_sym(self.grad_v[i], 0.0);
        if self.split_by_parts() {
            self.split
                .stress(&self.material, &rate, self.history.damage[i])
        } else {
            self.material.stress(&rate)
        }
    }

    /// Whether the stress is degraded by a split by parts (only with a
    /// damage law).
    #[inline]
    fn split_by_parts(&self) -> bool {
        D::ACTIVE && self.split.by_parts()
    }
}

/// The outer product `a ⊗ b` (entry `[row r][col c] = a_r b_c`).
#[inline]
pub(crate) fn outer(a: DVec2, b: DVec2) -> DMat2 {
    DMat2::from_cols(a * b.x, a * b.y)
}

/// The inverse of `m`, or the identity where `m` is (near) singular, as for
/// an isolated particle or one with neighbours on a line only.
#[inline]
pub(crate) fn invert_or_identity(m: DMat2) -> DMat2 {
    let det = m.determinant();
    let scale = m.x_axis.length_squared() + m.y_axis.length_squared();
    if det.abs() > 1e-6 * scale && det.is_finite() {
        m.inverse()
    } else {
        DMat2::IDENTITY
    }
}

/// The force pass as a [`lanes::Rows`] kernel.
struct ForceRows<'a, K, C, S, D, E, BS> {
    solver: &'a UpdatedLagrangianSolver<K, C, S, D, E, BS>,
    p: &'a Particles,
}

impl<
        K: Kernel,
        C: Constitutive,
        S: NeighbourSearch,
        D: DamageLaw,
        E: EquationOfState,
        BS: BondStore,
    > lanes::Rows for ForceRows<'_, K, C, S, D, E, BS>
{
    type Out<'a> = (&'a mut [DVec2], Option<&'a mut [f64]>);
    type Ret = ();

    #[inline(always)]
    fn rows(&self, first: usize, (acc, mut energy): Self::Out<'_>, build: lanes::Build) {
        let wide = build.avx2().filter(|_| self.solver.lanes_fit(self.p));
        for (r, (o, i)) in acc.iter_mut().zip(first..).enumerate() {
            let (a, e) = self.solver.force_row(self.p, i, wide);
            *o = a;
            if let Some(de) = energy.as_deref_mut() {
                de[r] = e;
            }
        }
    }
}

/// The pair arrays of the updated-Lagrangian solver, out of it while a
/// pass fills them.
struct PairArrays {
    idx: Vec<u32>,
    grad: Vec<DVec2>,
    w: Vec<f64>,
    row_end: Vec<usize>,
}

impl PairArrays {
    /// The three pair arrays for rows to be filled in parallel, and the
    /// rows' ends.
    fn split(&mut self) -> (SharedRows<'_>, &mut [usize]) {
        let rows = SharedRows {
            idx: parallel::SharedSlice::new(&mut self.idx),
            grad: parallel::SharedSlice::new(&mut self.grad),
            w: parallel::SharedSlice::new(&mut self.w),
        };
        (rows, &mut self.row_end)
    }
}

/// The pair arrays shared by the tasks that fill their rows.
struct SharedRows<'a> {
    idx: parallel::SharedSlice<'a, u32>,
    grad: parallel::SharedSlice<'a, DVec2>,
    w: parallel::SharedSlice<'a, f64>,
}

impl SharedRows<'_> {
    /// Row `i`'s room (`list.offsets[i]..list.offsets[i + 1]`) in each
    /// array.
    ///
    /// # Safety
    /// No other task may use row `i` while the slices live.
    #[allow(clippy::type_complexity, clippy::mut_from_ref)]
    unsafe fn row(&self, list: &NeighbourList, i: usize) -> (&mut [u32], &mut [DVec2], &mut [f64]) {
        let r = list.offsets[i]..list.offsets[i + 1];
        // SAFETY: the caller's contract; rows do not overlap.
        unsafe {
            (
                self.idx.range_mut(r.clone()),
                self.grad.range_mut(r.clone()),
                self.w.range_mut(r),
            )
        }
    }
}

/// One row's pairs: neighbour, kernel gradient and value of pair `k` at
/// `idx[k]`, `grad[k]`, `w[k]`; `first` is the row's first pair index in
/// the solver's pair arrays (for the bond factors).
#[derive(Debug, Clone, Copy)]
struct RowPairs<'a> {
    idx: &'a [u32],
    grad: &'a [DVec2],
    w: &'a [f64],
    first: usize,
}

/// One partial sum of [`UpdatedLagrangianSolver::rate_sums`].
#[derive(Debug, Clone, Copy)]
struct RateSums {
    grad: DMat2,
    drho: f64,
    xsph: DVec2,
}

impl RateSums {
    /// The sums as `[grad xx, grad yx, grad xy, grad yy, drho, xsph x,
    /// xsph y]` (the gradient entry by entry in glam's order), as the lane
    /// passes hold them.
    #[inline(always)]
    fn entries(&self) -> [f64; 7] {
        let g = self.grad.to_cols_array();
        [g[0], g[1], g[2], g[3], self.drho, self.xsph.x, self.xsph.y]
    }

    /// The sums from their [`Self::entries`].
    #[inline(always)]
    fn from_entries(e: [f64; 7]) -> Self {
        Self {
            grad: DMat2::from_cols_array(&[e[0], e[1], e[2], e[3]]),
            drho: e[4],
            xsph: DVec2::new(e[5], e[6]),
        }
    }
}

impl Default for RateSums {
    /// All zero (glam's default matrix is the identity).
    fn default() -> Self {
        Self {
            grad: DMat2::ZERO,
            drho: 0.0,
            xsph: DVec2::ZERO,
        }
    }
}

/// The per-particle outputs of the rates pass for one chunk of rows, and
/// where the rows' pairs end.
struct RatesOut<'a> {
    grad: &'a mut [DMat2],
    drho: &'a mut [f64],
    xsph: &'a mut [DVec2],
    rate: &'a mut [SymTensor2],
    ends: &'a mut [usize],
}

/// The rates pass as a [`lanes::Rows`] kernel: with `pack`, each row's
/// pairs are packed first ([`UpdatedLagrangianSolver::pack_row`]) and
/// their ends written; without, the rows are read as they are.
struct RatesRows<'a, K, C, S, D, E, BS> {
    solver: &'a UpdatedLagrangianSolver<K, C, S, D, E, BS>,
    p: &'a Particles,
    rows: &'a SharedRows<'a>,
    pack: bool,
}

impl<
        K: Kernel,
        C: Constitutive,
        S: NeighbourSearch,
        D: DamageLaw,
        E: EquationOfState,
        BS: BondStore,
    > lanes::Rows for RatesRows<'_, K, C, S, D, E, BS>
{
    type Out<'a> = RatesOut<'a>;
    type Ret = ();

    #[inline(always)]
    fn rows(&self, first: usize, mut out: RatesOut<'_>, build: lanes::Build) {
        let wide = build.avx2().filter(|_| self.solver.lanes_fit(self.p));
        for r in 0..out.grad.len() {
            let (s, i) = (self.solver, first + r);
            let start = s.neighbours.offsets[i];
            // SAFETY: row i belongs to this chunk only.
            let (idx, grad, w) = unsafe { self.rows.row(&s.neighbours, i) };
            let n = if self.pack {
                let n = s.pack_row(self.p, i, idx, grad, w);
                out.ends[r] = start + n;
                n
            } else {
                out.ends[r] - start
            };
            let row = RowPairs {
                idx: &idx[..n],
                grad: &grad[..n],
                w: &w[..n],
                first: start,
            };
            s.rate_row(self.p, i, row, &mut out, r, wide);
        }
    }
}
