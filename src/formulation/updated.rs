//! Updated-Lagrangian SPH: the seed paper's equations (4)–(6).

use super::lanes;
use super::{
    build_bonds, closure_acceleration, ArtificialStress, ArtificialViscosity, Formulation,
    FormulationSpec, SolverParts,
};
use crate::bonds::{BondStore, PseudoSprings};
use crate::damage::{DamageHistory, DamageLaw};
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
use std::ops::Range;
use std::sync::OnceLock;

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
pub struct UpdatedLagrangian<E = LinearEos> {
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
}

impl UpdatedLagrangian<LinearEos> {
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
        }
    }
}

impl<E: EquationOfState> UpdatedLagrangian<E> {
    /// The same options with the pressure of `eos` (used by
    /// [`UlStress::EosDeviator`]).
    pub fn with_equation_of_state<E2: EquationOfState>(self, eos: E2) -> UpdatedLagrangian<E2> {
        UpdatedLagrangian {
            stress: self.stress,
            viscosity: self.viscosity,
            artificial_stress: self.artificial_stress,
            kernel_correction: self.kernel_correction,
            xsph: self.xsph,
            energy_equation: self.energy_equation,
            neighbour_skin: self.neighbour_skin,
            equation_of_state: Some(eos),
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

impl<E: EquationOfState> FormulationSpec for UpdatedLagrangian<E> {
    type Solver<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw> =
        UpdatedLagrangianSolver<K, C, S, D, E>;

    fn into_solver<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw>(
        self,
        parts: SolverParts<K, C, S, D>,
        particles: &Particles,
    ) -> Result<Self::Solver<K, C, S, D>> {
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
pub struct UpdatedLagrangianSolver<K, C, S, D, E = LinearEos> {
    opts: UpdatedLagrangian<E>,
    /// The equation of state of [`UlStress::EosDeviator`].
    eos: E,
    law: D,
    history: DamageHistory,
    can_damage: Option<Vec<bool>>,
    springs: Option<PseudoSprings>,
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

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, E: EquationOfState>
    UpdatedLagrangianSolver<K, C, S, D, E>
{
    fn new(
        opts: UpdatedLagrangian<E>,
        mut parts: SolverParts<K, C, S, D>,
        p: &Particles,
    ) -> Result<Self> {
        let n = p.len();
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
            history: DamageHistory::new(n, parts.damage.threshold()),
            can_damage: parts.can_damage.clone(),
            law: parts.damage.clone(),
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

    /// Kernel values and gradients of every neighbour pair at the current
    /// positions, computed once and read by every pair loop of the step.
    fn update_pairs(&mut self, p: &Particles) {
        if self.springs.is_none() {
            self.take_inside_support(p);
            return;
        }
        let nl = &self.neighbours;
        let k = self.kernel;
        let n = nl.len();
        self.pair_grad.resize(nl.pair_count(), DVec2::ZERO);
        self.pair_w.resize(nl.pair_count(), 0.0);
        let grad = crate::parallel::SharedSlice::new(&mut self.pair_grad);
        let w = crate::parallel::SharedSlice::new(&mut self.pair_w);
        crate::parallel::for_each_index(n, |i| {
            let xi = p.position[i];
            let row = nl.offsets[i]..nl.offsets[i + 1];
            // SAFETY: each pair index c belongs to exactly one particle i.
            let (grad, w) = unsafe { (grad.range_mut(row.clone()), w.range_mut(row.clone())) };
            for (g, c) in grad.iter_mut().zip(row) {
                *g = xi - p.position[nl.indices[c] as usize];
            }
            // The separations become gradients, several pairs at a time.
            k.gradients_and_values(grad, w);
        });
    }

    /// Packs, at the front of each row's room in `neighbours` (the Verlet
    /// list's rows), the pairs closer than the kernel support at the current
    /// positions, with their kernel values and gradients, and records where
    /// each row ends. The pairs left out contribute exact zeros to every
    /// sum, so results are those of the whole list, at the cost of the
    /// pairs that count; one pass, without counting the pairs first.
    fn take_inside_support(&mut self, p: &Particles) {
        use rayon::prelude::*;
        self.prepare_rows();
        let mut arrays = self.take_pair_arrays();
        {
            let this = &*self;
            let (rows, row_end) = arrays.split();
            row_end
                .par_iter_mut()
                .with_min_len(parallel::MIN_LEN)
                .enumerate()
                .for_each(|(i, end)| {
                    let start = this.neighbours.offsets[i];
                    // SAFETY: row i is packed by this task only.
                    let (idx, grad, w) = unsafe { rows.row(&this.neighbours, i) };
                    *end = start + this.pack_row(p, i, idx, grad, w);
                });
        }
        self.put_pair_arrays(arrays);
    }

    /// Sizes the pair arrays to the Verlet list's rows after a search.
    fn prepare_rows(&mut self) {
        if self.verlet_fresh {
            let verlet = &self.verlet;
            self.neighbours.offsets.clone_from(&verlet.offsets);
            let pairs = verlet.pair_count();
            self.neighbours.indices.resize(pairs, 0);
            self.pair_grad.resize(pairs, DVec2::ZERO);
            self.pair_w.resize(pairs, 0.0);
            self.row_end.resize(verlet.len(), 0);
            self.verlet_fresh = false;
        }
    }

    /// The pair arrays, taken out of the solver while a pass fills them.
    fn take_pair_arrays(&mut self) -> PairArrays {
        PairArrays {
            idx: std::mem::take(&mut self.neighbours.indices),
            grad: std::mem::take(&mut self.pair_grad),
            w: std::mem::take(&mut self.pair_w),
            row_end: std::mem::take(&mut self.row_end),
        }
    }

    /// Puts back what [`Self::take_pair_arrays`] took; the plain list of
    /// [`Formulation::neighbours`] is then out of date.
    fn put_pair_arrays(&mut self, a: PairArrays) {
        self.neighbours.indices = a.idx;
        self.pair_grad = a.grad;
        self.pair_w = a.w;
        self.row_end = a.row_end;
        self.compact = OnceLock::new();
    }

    /// Packs particle `i`'s Verlet candidates inside the kernel support
    /// into the front of its row (`idx`, `grad`, `w`), with their kernel
    /// gradients and values; returns how many there are.
    #[inline(always)]
    fn pack_row(
        &self,
        p: &Particles,
        i: usize,
        idx: &mut [u32],
        grad: &mut [DVec2],
        w: &mut [f64],
    ) -> usize {
        let support = self.kernel.support_radius();
        let r2 = support * support;
        let xi = p.position[i];
        let mut c = 0;
        for &j in self.verlet.neighbours(i) {
            let x_ij = xi - p.position[j as usize];
            if x_ij.length_squared() < r2 {
                idx[c] = j;
                grad[c] = x_ij;
                c += 1;
            }
        }
        // The separations become gradients, several pairs at a time.
        self.kernel
            .gradients_and_values(&mut grad[..c], &mut w[..c]);
        c
    }

    /// The pairs of particle `i`: indices into `neighbours.indices`,
    /// `pair_grad` and `pair_w`.
    #[inline(always)]
    fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.neighbours.offsets[i]..self.row_end[i]
    }

    /// The pairs of particle `i` with their kernel gradients and values.
    #[cfg(test)]
    fn row_pairs(&self, i: usize) -> RowPairs<'_> {
        let r = self.row(i);
        RowPairs {
            idx: &self.neighbours.indices[r.clone()],
            grad: &self.pair_grad[r.clone()],
            w: &self.pair_w[r.clone()],
            first: r.start,
        }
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

    /// Velocity gradient `Σ_j V_j (v_j - v_i) ⊗ L_i ∇_i W_ij` of the field
    /// `v` for particle `i`.
    #[inline]
    fn gradient_of(&self, v: &[DVec2], i: usize) -> DMat2 {
        let li = self.correction[i];
        let nl = &self.neighbours;
        let mut g = DMat2::ZERO;
        for c in self.row(i) {
            let j = nl.indices[c] as usize;
            let gw = self.corrected(li, self.pair_grad[c]);
            g += outer(v[j] - v[i], gw) * (self.volume[j] * self.weight(c));
        }
        g
    }

    #[inline]
    fn corrected(&self, l: DMat2, g: DVec2) -> DVec2 {
        if self.opts.kernel_correction {
            l.transpose() * g
        } else {
            g
        }
    }

    /// Cauchy stress of the internal state at density `rho`.
    #[inline]
    fn elastic_stress(&self, state: &SymTensor2, rho: f64) -> SymTensor2 {
        match self.opts.stress {
            UlStress::TotalStrain => self.material.stress(state),
            UlStress::EosDeviator => *state - SymTensor2::IDENTITY * self.eos.pressure(rho),
        }
    }

    /// Stress divergence `Σ_j m_j (σ_i/ρ_i² L_i + σ_j/ρ_j² L_j) ∇_i W_ij` for
    /// a stress field `sigma`, for particle `i`.
    #[inline]
    fn divergence_of(&self, p: &Particles, sigma: &[SymTensor2], i: usize) -> DVec2 {
        let li = self.correction[i];
        let si = sigma[i] * (1.0 / (p.density[i] * p.density[i]));
        let nl = &self.neighbours;
        let mut a = DVec2::ZERO;
        for c in self.row(i) {
            let j = nl.indices[c] as usize;
            let g = self.pair_grad[c];
            let sj = sigma[j] * (1.0 / (p.density[j] * p.density[j]));
            let lj = self.correction[j];
            a +=
                (si.dot_vec(self.corrected(li, g)) + sj.dot_vec(self.corrected(lj, g))) * p.mass[j];
        }
        a
    }
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, E: EquationOfState>
    UpdatedLagrangianSolver<K, C, S, D, E>
{
    /// Whether the force pass sums each row in four interleaved partial
    /// sums ([`Self::force_row`]): without kernel correction and the energy
    /// equation.
    fn force_in_lanes(&self) -> bool {
        !self.opts.kernel_correction && !self.opts.energy_equation
    }

    /// Whether every array the lane groups read without bounds checks has
    /// the length of the neighbour list's particle count, below which all
    /// its indices lie (each list is checked by `lanes::check_list` when
    /// searched).
    #[inline]
    fn lanes_fit(&self, p: &Particles) -> bool {
        let n = self.neighbours.len();
        [
            p.position.len(),
            p.velocity.len(),
            p.density.len(),
            p.mass.len(),
            self.stress_total.len(),
            self.art.len(),
            self.volume.len(),
        ]
        .iter()
        .all(|&len| len == n)
    }

    /// Pair `c = (i, j)`'s viscosity `Π_ij` (0 without) and its pair term
    /// `force - Π_ij ∇W + f^n (R_i + R_j) ∇W` for the stress part `force`
    /// of the term (the unit of `σ/ρ²` times 1/m). With `FUSED`, each
    /// product that is added is rounded with the sum ([`mul_add`]), as the
    /// lane passes compute it.
    #[inline(always)]
    fn viscous_and_artificial<const FUSED: bool>(
        &self,
        p: &Particles,
        (i, j, c): (usize, usize, usize),
        force: DVec2,
    ) -> (f64, DVec2) {
        let g = self.pair_grad[c];
        let mut pi = 0.0;
        if let Some(av) = self.opts.viscosity {
            let rho_bar = 0.5 * (p.density[i] + p.density[j]);
            let (v_ij, x_ij) = (p.velocity[i] - p.velocity[j], p.position[i] - p.position[j]);
            pi = if FUSED {
                av.pi_fused(v_ij, x_ij, self.h, self.c0, rho_bar)
            } else {
                av.pi(v_ij, x_ij, self.h, self.c0, rho_bar)
            };
        }
        let mut t = DVec2::new(
            mul_add::<FUSED>(-g.x, pi, force.x),
            mul_add::<FUSED>(-g.y, pi, force.y),
        );
        if let Some(asr) = self.opts.artificial_stress {
            let f = asr.pair_factor(self.pair_w[c], self.inv_w_dx);
            let r = dot_vec::<FUSED>(&(self.art[i] + self.art[j]), g);
            t = DVec2::new(mul_add::<FUSED>(r.x, f, t.x), mul_add::<FUSED>(r.y, f, t.y));
        }
        (pi, t)
    }

    /// Adds pair `c` of row `i`'s share of the acceleration (m/s²),
    /// `m_j f_ij (σ_i/ρ_i² + σ_j/ρ_j² - Π_ij + f^n (R_i + R_j)) ∇_i W_ij`,
    /// without kernel correction, to `sum`, with fused multiply–adds as
    /// [`Self::force_groups`] computes it.
    #[inline(always)]
    fn add_force_term(&self, p: &Particles, i: usize, c: usize, sum: &mut DVec2) {
        let j = self.neighbours.indices[c] as usize;
        let g = self.pair_grad[c];
        let force =
            dot_vec::<true>(&self.stress_total[i], g) + dot_vec::<true>(&self.stress_total[j], g);
        let (_, t) = self.viscous_and_artificial::<true>(p, (i, j, c), force);
        let mw = p.mass[j] * self.weight(c);
        *sum = DVec2::new(t.x.mul_add(mw, sum.x), t.y.mul_add(mw, sum.y));
    }

    /// Row `i`'s pair sum as four partial sums, pair `k` of the row into
    /// sum `k mod 4`, then `(s0 + s1) + (s2 + s3)`; with `wide` (AVX2) the
    /// full groups of four pairs run one pair per lane, with the same
    /// operations in the same order, so both give the same bits.
    #[inline(always)]
    fn force_row(&self, p: &Particles, i: usize, wide: bool) -> DVec2 {
        let Range { start, end } = self.row(i);
        let mut first = start;
        let mut sums = [DVec2::ZERO; 4];
        #[cfg(target_arch = "x86_64")]
        if wide {
            first = start + (end - start) / 4 * 4;
            sums = self.force_groups(p, i, start..first);
        }
        let _ = wide;
        for (k, c) in (first..end).enumerate() {
            self.add_force_term(p, i, c, &mut sums[k % 4]);
        }
        let a = (sums[0] + sums[1]) + (sums[2] + sums[3]);
        match &self.springs {
            Some(springs) => {
                a + closure_acceleration(
                    springs,
                    i,
                    &p.position,
                    p.mass[i],
                    self.material.p_wave_modulus(),
                    self.dx,
                )
            }
            None => a,
        }
    }

    /// [`Self::add_force_term`] summed over `pairs` of row `i`, a whole number
    /// of groups of four, pair `4g + l` into lane `l`: the same operations
    /// in the same order, one pair per lane. AVX2 only, and only where
    /// [`Self::lanes_fit`] holds: the neighbours' data are read without
    /// bounds checks.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn force_groups(&self, p: &Particles, i: usize, pairs: std::ops::Range<usize>) -> [DVec2; 4] {
        use super::simd::{F64x4, Vec2x4};
        let nl = &self.neighbours;
        let splat = F64x4::splat;
        let (xi, vi, rho_i) = (p.position[i], p.velocity[i], p.density[i]);
        let (si, ri) = (self.stress_total[i], self.art[i]);
        let (sxx, syy, sxy) = (splat(si.xx), splat(si.yy), splat(si.xy));
        let (rxx, ryy, rxy) = (splat(ri.xx), splat(ri.yy), splat(ri.xy));
        let (xix, xiy, vix, viy) = (splat(xi.x), splat(xi.y), splat(vi.x), splat(vi.y));
        let rho_i = splat(rho_i);
        let h = self.h;
        let hh = splat(0.01 * h * h);
        let (h, half) = (splat(h), splat(0.5));
        let visc = self.opts.viscosity;
        let (alpha_c, beta) = visc.map_or((splat(0.0), splat(0.0)), |av| {
            (splat(av.alpha * self.c0), splat(av.beta))
        });
        let asr = self.opts.artificial_stress;
        let inv_w_dx = splat(self.inv_w_dx);
        /// Lanes `f(j[0]), …, f(j[3])`.
        #[inline(always)]
        fn lanes_at(j: [usize; 4], f: impl Fn(usize) -> f64) -> F64x4 {
            F64x4::from_fn(|l| f(j[l]))
        }
        let (mut ax, mut ay) = (F64x4::zero(), F64x4::zero());
        for c in pairs.step_by(4) {
            let j: [usize; 4] = std::array::from_fn(|l| nl.indices[c + l] as usize);
            // Per-particle data at the neighbours, read unchecked.
            // SAFETY: every index of the list is below its particle count
            // (`check_list` at each search), which is the length of every
            // array read here (`lanes_fit`, checked by the caller).
            let (st, art) = (&self.stress_total, &self.art);
            let get = |v: &[SymTensor2], k: usize| unsafe { *v.get_unchecked(k) };
            // SAFETY: as above.
            let scalar = |v: &[f64]| unsafe { F64x4::gather_unchecked(v, j) };
            let g = Vec2x4::load(&self.pair_grad[c..c + 4]);
            let sjxx = lanes_at(j, |k| get(st, k).xx);
            let sjyy = lanes_at(j, |k| get(st, k).yy);
            let sjxy = lanes_at(j, |k| get(st, k).xy);
            let fx = sxy.mul_add(g.y, sxx * g.x) + sjxy.mul_add(g.y, sjxx * g.x);
            let fy = syy.mul_add(g.y, sxy * g.x) + sjyy.mul_add(g.y, sjxy * g.x);
            let mut pi = F64x4::zero();
            if visc.is_some() {
                // SAFETY: as above.
                let (xj, vj) = unsafe {
                    (
                        Vec2x4::gather_unchecked(&p.position, j),
                        Vec2x4::gather_unchecked(&p.velocity, j),
                    )
                };
                let rho_j = scalar(&p.density);
                let (x, y) = (xix - xj.x, xiy - xj.y);
                let (u, v) = (vix - vj.x, viy - vj.y);
                let rho_bar = half * (rho_i + rho_j);
                // ArtificialViscosity::pi_fused, term for term.
                let vx = u.mul_add(x, v * y);
                let q = x.mul_add(x, y * y) + hh;
                let hv = h * vx;
                let num = hv * beta.mul_sub(hv, alpha_c * q);
                pi = vx.zero_where_non_negative(num / (q * q * rho_bar));
            }
            let mut tx = g.x.neg_mul_add(pi, fx);
            let mut ty = g.y.neg_mul_add(pi, fy);
            if let Some(asr) = asr {
                let f = if asr.exponent == 4 {
                    // ArtificialStress::pair_factor, term for term.
                    let f = F64x4::load(&self.pair_w[c..c + 4]) * inv_w_dx;
                    let f2 = f * f;
                    f2 * f2
                } else {
                    F64x4::from_fn(|l| asr.pair_factor(self.pair_w[c + l], self.inv_w_dx))
                };
                let qxx = rxx + lanes_at(j, |k| get(art, k).xx);
                let qyy = ryy + lanes_at(j, |k| get(art, k).yy);
                let qxy = rxy + lanes_at(j, |k| get(art, k).xy);
                tx = qxy.mul_add(g.y, qxx * g.x).mul_add(f, tx);
                ty = qyy.mul_add(g.y, qxy * g.x).mul_add(f, ty);
            }
            let mj = scalar(&p.mass);
            let mjw = match &self.springs {
                Some(s) => mj * F64x4::from_fn(|l| s.factor(c + l)),
                None => mj,
            };
            ax = tx.mul_add(mjw, ax);
            ay = ty.mul_add(mjw, ay);
        }
        let (x, y) = (ax.to_array(), ay.to_array());
        std::array::from_fn(|l| DVec2::new(x[l], y[l]))
    }

    /// Velocity gradient `Σ_j V_j f_ij (v_j - v_i) ⊗ L_i ∇_i W_ij`, density
    /// rate `-Σ_j m_j f_ij (v_j - v_i) · ∇_i W_ij` and the XSPH sum
    /// `Σ_j m_j / ρ̄_ij W_ij (v_j - v_i)` (zero without XSPH) of row `i`.
    /// Without kernel correction each is summed as four partial sums, like
    /// [`Self::force_row`], in AVX2 lanes with `wide`.
    #[inline(always)]
    fn rate_sums(
        &self,
        p: &Particles,
        i: usize,
        row: RowPairs<'_>,
        wide: bool,
    ) -> (DMat2, f64, DVec2) {
        let len = row.idx.len();
        if self.opts.kernel_correction {
            let mut sums = RateSums::default();
            for k in 0..len {
                self.add_rate_term::<false>(p, i, &row, k, &mut sums);
            }
            return (sums.grad, sums.drho, sums.xsph);
        }
        let mut first = 0;
        let mut sums = [RateSums::default(); 4];
        #[cfg(target_arch = "x86_64")]
        if wide {
            first = len / 4 * 4;
            sums = self.rate_groups(p, i, &row, first);
        }
        let _ = wide;
        for k in first..len {
            self.add_rate_term::<true>(p, i, &row, k, &mut sums[k % 4]);
        }
        let [a, b, c, d] = sums;
        (
            (a.grad + b.grad) + (c.grad + d.grad),
            (a.drho + b.drho) + (c.drho + d.drho),
            (a.xsph + b.xsph) + (c.xsph + d.xsph),
        )
    }

    /// Adds pair `k` of row `i` (`row`) to the rate sums `s`; with
    /// `FUSED`, each product that is added is rounded with the sum
    /// ([`mul_add`]), as [`Self::rate_groups`] computes it.
    #[inline(always)]
    fn add_rate_term<const FUSED: bool>(
        &self,
        p: &Particles,
        i: usize,
        row: &RowPairs<'_>,
        k: usize,
        s: &mut RateSums,
    ) {
        let j = row.idx[k] as usize;
        let gw = row.grad[k];
        let v = p.velocity[j] - p.velocity[i];
        let w = self.weight(row.first + k);
        // outer(v, g) (V_j w), entry by entry, added to the sum.
        let g = self.corrected(self.correction[i], gw);
        let vw = self.volume[j] * w;
        let (m, fma) = (&mut s.grad, mul_add::<FUSED>);
        m.x_axis = DVec2::new(
            fma(v.x * g.x, vw, m.x_axis.x),
            fma(v.y * g.x, vw, m.x_axis.y),
        );
        m.y_axis = DVec2::new(
            fma(v.x * g.y, vw, m.y_axis.x),
            fma(v.y * g.y, vw, m.y_axis.y),
        );
        let v_dot_g = fma(v.y, gw.y, v.x * gw.x);
        s.drho = fma(-(p.mass[j] * w), v_dot_g, s.drho);
        if self.opts.xsph.is_some() {
            let rho_bar = 0.5 * (p.density[i] + p.density[j]);
            let kw = p.mass[j] / rho_bar * row.w[k];
            s.xsph = DVec2::new(fma(v.x, kw, s.xsph.x), fma(v.y, kw, s.xsph.y));
        }
    }

    /// [`Self::add_rate_term`] over the first `groups` pairs of row `i`
    /// (`row`, no kernel correction), a whole number of groups of four,
    /// pair `4g + l` into lane `l`. AVX2 only.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn rate_groups(
        &self,
        p: &Particles,
        i: usize,
        row: &RowPairs<'_>,
        groups: usize,
    ) -> [RateSums; 4] {
        use super::simd::{F64x4, Vec2x4};
        let splat = F64x4::splat;
        let (vi, rho_i) = (p.velocity[i], p.density[i]);
        let (vix, viy, rho_i, half) = (splat(vi.x), splat(vi.y), splat(rho_i), splat(0.5));
        let xsph = self.opts.xsph.is_some();
        let z = F64x4::zero();
        let (mut gxx, mut gyx, mut gxy, mut gyy) = (z, z, z, z);
        let (mut d, mut sx, mut sy) = (z, z, z);
        for k in (0..groups).step_by(4) {
            let j: [usize; 4] = std::array::from_fn(|l| row.idx[k + l] as usize);
            let g = Vec2x4::load(&row.grad[k..k + 4]);
            // SAFETY: every index of the list is below its particle count
            // (`check_list` at each search), which is the length of every
            // array read here (`lanes_fit`, checked by the caller).
            let vj = unsafe { Vec2x4::gather_unchecked(&p.velocity, j) };
            let scalar = |v: &[f64]| unsafe { F64x4::gather_unchecked(v, j) };
            let (u, v) = (vj.x - vix, vj.y - viy);
            let mj = scalar(&p.mass);
            let vol = scalar(&self.volume);
            let (vw, mw) = match &self.springs {
                Some(s) => {
                    let w = F64x4::from_fn(|l| s.factor(row.first + k + l));
                    (vol * w, mj * w)
                }
                None => (vol, mj),
            };
            // outer(v_ji, g) (V_j w), entry by entry, added to the sum.
            gxx = (u * g.x).mul_add(vw, gxx);
            gyx = (v * g.x).mul_add(vw, gyx);
            gxy = (u * g.y).mul_add(vw, gxy);
            gyy = (v * g.y).mul_add(vw, gyy);
            d = mw.neg_mul_add(v.mul_add(g.y, u * g.x), d);
            if xsph {
                let rho_j = scalar(&p.density);
                let rho_bar = half * (rho_i + rho_j);
                let kw = mj / rho_bar * F64x4::load(&row.w[k..k + 4]);
                sx = u.mul_add(kw, sx);
                sy = v.mul_add(kw, sy);
            }
        }
        let (gxx, gyx, gxy, gyy) = (
            gxx.to_array(),
            gyx.to_array(),
            gxy.to_array(),
            gyy.to_array(),
        );
        let (d, sx, sy) = (d.to_array(), sx.to_array(), sy.to_array());
        std::array::from_fn(|l| RateSums {
            grad: DMat2::from_cols(DVec2::new(gxx[l], gyx[l]), DVec2::new(gxy[l], gyy[l])),
            drho: d[l],
            xsph: DVec2::new(sx[l], sy[l]),
        })
    }

    /// Rates of particle `i` into row `r` of `out`.
    #[inline(always)]
    fn rate_row(
        &self,
        p: &Particles,
        i: usize,
        row: RowPairs<'_>,
        out: &mut RatesOut<'_>,
        r: usize,
        wide: bool,
    ) {
        let (g, d, x) = self.rate_sums(p, i, row, wide);
        out.grad[r] = g;
        out.drho[r] = d;
        if let Some(eps) = self.opts.xsph {
            out.xsph[r] = x * eps;
        }
        let rs = SymTensor2::from_mat2_sym(g, 0.0);
        let spin = jaumann_rate(&self.state[i], spin_rate(&g));
        out.rate[r] = match self.opts.stress {
            UlStress::TotalStrain => rs + spin,
            UlStress::EosDeviator => {
                (rs.deviatoric() * (2.0 * self.material.shear_modulus())) + spin
            }
        };
    }

    /// History, damage and dissipation of every particle from its total
    /// strain, then the bond factors.
    fn update_damage(&mut self, p: &Particles) {
        self.history.update_all(
            &self.law,
            &self.material,
            &self.state,
            |i| p.mass[i] / p.density[i],
            self.can_damage.as_deref(),
        );
        if let Some(s) = &mut self.springs {
            s.update(&self.history.damage);
        }
    }
}

/// `a · b + c`: rounded once (`f64::mul_add`) where `FUSED`, as the lane
/// passes compute their sums; rounded after the product and after the sum
/// elsewhere.
#[inline(always)]
fn mul_add<const FUSED: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// `A · v` of a symmetric tensor, `(xx v_x + xy v_y, xy v_x + yy v_y)`,
/// each entry as `mul_add::<FUSED>` of its second product onto its first
/// (without `FUSED`, the bits of [`SymTensor2::dot_vec`]).
#[inline(always)]
fn dot_vec<const FUSED: bool>(a: &SymTensor2, v: DVec2) -> DVec2 {
    DVec2::new(
        mul_add::<FUSED>(a.xy, v.y, a.xx * v.x),
        mul_add::<FUSED>(a.yy, v.y, a.xy * v.x),
    )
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

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, E: EquationOfState> Formulation
    for UpdatedLagrangianSolver<K, C, S, D, E>
{
    type Saved = UlSaved;

    fn name(&self) -> &'static str {
        "updated-lagrangian"
    }

    fn compute_rates(&mut self, p: &Particles) -> Result<()> {
        use rayon::prelude::*;
        let skin = self.opts.neighbour_skin * self.kernel.support_radius();
        let bonded = self.springs.is_some();
        // Two particles' separation has changed by at most the diagonal of
        // the box of all displacements since the search, so a pair that
        // was outside the searched radius stays outside the support until
        // that diagonal reaches the skin. (A NaN is ignored here as by
        // `f64::min`; the step's checks report it.)
        let (lo, hi) = self
            .searched_at
            .par_iter()
            .zip(&p.position)
            .with_min_len(parallel::MIN_LEN)
            .map(|(a, b)| (*b - *a, *b - *a))
            .reduce(
                || (DVec2::INFINITY, DVec2::NEG_INFINITY),
                |x, y| (x.0.min(y.0), x.1.max(y.1)),
            );
        // False for a NaN spread, which searches again.
        let within_skin = (hi - lo).length_squared() < skin * skin;
        if !bonded && !within_skin {
            self.search
                .search(&p.position, self.search_radius(), &mut self.verlet)?;
            lanes::check_list(&self.verlet, p.len())?;
            self.verlet_fresh = true;
            self.searched_at.clone_from(&p.position);
        }
        // Without bonds and kernel correction each row's pairs are packed in
        // the rates pass itself, while the row is in cache; otherwise first,
        // for the correction.
        let pack = self.springs.is_none() && !self.opts.kernel_correction;
        if pack {
            self.prepare_rows();
        } else {
            self.update_pairs(p);
            self.update_correction(p);
        }
        parallel::fill(&mut self.volume, |i| p.mass[i] / p.density[i]);
        let mut arrays = self.take_pair_arrays();
        let mut grad = std::mem::take(&mut self.grad_v);
        let mut drho = std::mem::take(&mut self.density_rate);
        let mut xsph = std::mem::take(&mut self.xsph);
        let mut rate = std::mem::take(&mut self.state_rate);
        {
            const C: usize = lanes::CHUNK;
            let build = self.build;
            let (rows, row_end) = arrays.split();
            let kernel = RatesRows {
                solver: &*self,
                p,
                rows: &rows,
                pack,
            };
            (
                grad.par_chunks_mut(C),
                drho.par_chunks_mut(C),
                xsph.par_chunks_mut(C),
                rate.par_chunks_mut(C),
                row_end.par_chunks_mut(C),
            )
                .into_par_iter()
                .enumerate()
                .for_each(|(c, (grad, drho, xsph, rate, ends))| {
                    let out = RatesOut {
                        grad,
                        drho,
                        xsph,
                        rate,
                        ends,
                    };
                    lanes::run(&kernel, build, c * C, out);
                });
        }
        self.put_pair_arrays(arrays);
        self.grad_v = grad;
        self.density_rate = drho;
        self.xsph = xsph;
        self.state_rate = rate;
        Ok(())
    }

    fn advance(&mut self, dt: f64, p: &mut Particles) {
        use rayon::prelude::*;
        (
            self.state.par_iter_mut(),
            self.state_rate.par_iter(),
            p.density.par_iter_mut(),
            self.density_rate.par_iter(),
        )
            .into_par_iter()
            .with_min_len(parallel::MIN_LEN)
            .for_each(|(s, r, rho, d)| {
                *s += *r * dt;
                *rho += d * dt;
            });
        if self.opts.energy_equation {
            self.energy
                .iter_mut()
                .zip(&self.energy_rate)
                .for_each(|(e, d)| *e += d * dt);
        }
    }

    fn accelerations(&mut self, p: &Particles, acc: &mut [DVec2]) {
        if D::ACTIVE {
            self.update_damage(p);
        }
        let beta = self.beta;
        let mut stress = std::mem::take(&mut self.stress);
        let mut scaled = std::mem::take(&mut self.stress_total);
        let mut art = std::mem::take(&mut self.art);
        {
            let this = &*self;
            let asr = this.opts.artificial_stress;
            parallel::fill3(&mut stress, &mut scaled, &mut art, |i, s, t, r| {
                let rho = p.density[i];
                *s = this.elastic_stress(&this.state[i], rho);
                let total = if beta > 0.0 {
                    *s + this
                        .material
                        .stress(&SymTensor2::from_mat2_sym(this.grad_v[i], 0.0))
                        * beta
                } else {
                    *s
                };
                // Stored divided by ρ², the form every pair term uses.
                *t = total * (1.0 / (rho * rho));
                if let Some(a) = asr {
                    *r = a.particle_term(s, rho);
                }
            });
        }
        self.stress = stress;
        self.stress_total = scaled;
        self.art = art;
        let mut de = std::mem::take(&mut self.energy_rate);
        let this = &*self;
        let kc = this.opts.kernel_correction;
        let energy = this.opts.energy_equation;
        if this.force_in_lanes() {
            de.fill(0.0);
            lanes::for_each_chunk(acc, &ForceRows { solver: this, p }, this.build);
            self.energy_rate = de;
            return;
        }
        parallel::fill2(acc, &mut de, |i, a_out, e_out| {
            // One pass over the pairs: stress divergence, viscosity,
            // artificial stress and (if asked) the energy equation.
            let nl = &this.neighbours;
            let vi = p.velocity[i];
            let li = this.correction[i];
            let si = this.stress_total[i];
            let mut a = DVec2::ZERO;
            let mut e = 0.0;
            for c in this.row(i) {
                let j = nl.indices[c] as usize;
                let g = this.pair_grad[c];
                let mj = p.mass[j];
                let sj = this.stress_total[j];
                let w = this.weight(c);
                let gj = if kc {
                    this.correction[j].transpose() * g
                } else {
                    g
                };
                let force = si.dot_vec(this.corrected(li, g)) + sj.dot_vec(gj);
                let (pi, t) = this.viscous_and_artificial::<false>(p, (i, j, c), force);
                a += t * (mj * w);
                if energy {
                    let tv = (si + sj - SymTensor2::IDENTITY * pi).dot_vec(g);
                    e -= 0.5 * mj * w * (vi - p.velocity[j]).dot(tv);
                }
            }
            if let Some(springs) = &this.springs {
                a += closure_acceleration(
                    springs,
                    i,
                    &p.position,
                    p.mass[i],
                    this.material.p_wave_modulus(),
                    this.dx,
                );
            }
            *a_out = a;
            *e_out = e;
        });
        self.energy_rate = de;
    }

    fn damage(&self) -> Option<&DamageHistory> {
        D::ACTIVE.then_some(&self.history)
    }

    fn bonds(&self) -> Option<&PseudoSprings> {
        self.springs.as_ref()
    }

    fn checkpoint(&self) -> serde_json::Value {
        serde_json::json!({
            "formulation": "updated-lagrangian",
            "state": self.state,
            "energy": self.energy,
            "energy_rate": self.energy_rate,
            "xsph": self.xsph,
            "history": self.history,
            "springs": self.springs,
        })
    }

    fn restore_checkpoint(&mut self, st: &serde_json::Value) -> Result<()> {
        use super::from_checkpoint;
        let state: Vec<SymTensor2> = from_checkpoint(st, "state")?;
        let energy: Vec<f64> = from_checkpoint(st, "energy")?;
        let energy_rate: Vec<f64> = from_checkpoint(st, "energy_rate")?;
        let xsph: Vec<DVec2> = from_checkpoint(st, "xsph")?;
        let history: DamageHistory = from_checkpoint(st, "history")?;
        let springs: Option<PseudoSprings> = from_checkpoint(st, "springs")?;
        let n = self.state.len();
        for (name, len, finite) in [
            ("state", state.len(), state.iter().all(|t| t.is_finite())),
            ("energy", energy.len(), energy.iter().all(|e| e.is_finite())),
            (
                "energy_rate",
                energy_rate.len(),
                energy_rate.iter().all(|e| e.is_finite()),
            ),
            ("xsph", xsph.len(), xsph.iter().all(|v| v.is_finite())),
        ] {
            let expected = match name {
                "state" => n,
                "energy" => self.energy.len(),
                "energy_rate" => self.energy_rate.len(),
                _ => self.xsph.len(),
            };
            if len != expected || !finite {
                return Err(Error::IncompatibleParts(format!(
                    "the checkpoint's `{name}` has {len} entries (this simulation {expected}) \
                     or a non-finite one"
                )));
            }
        }
        history.check_state(self.history.damage.len())?;
        super::check_springs_state(springs.as_ref(), self.springs.as_ref())?;
        self.state = state;
        self.energy = energy;
        self.energy_rate = energy_rate;
        self.xsph = xsph;
        self.history = history;
        self.springs = springs;
        Ok(())
    }

    fn drift_correction(&self) -> Option<&[DVec2]> {
        self.opts.xsph.map(|_| self.xsph.as_slice())
    }

    fn save(&self, p: &Particles) -> UlSaved {
        UlSaved {
            state: self.state.clone(),
            energy: self.energy.clone(),
            density: p.density.clone(),
        }
    }

    fn restore(&mut self, s: &UlSaved, p: &mut Particles) {
        self.state.clone_from(&s.state);
        self.energy.clone_from(&s.energy);
        p.density.clone_from(&s.density);
    }

    fn stress(&self) -> &[SymTensor2] {
        &self.stress
    }

    fn strain(&self, p: &Particles) -> Vec<SymTensor2> {
        match self.opts.stress {
            UlStress::TotalStrain => self.state.clone(),
            UlStress::EosDeviator => {
                // ε = S/(2G) + (vol/3) I with the volumetric strain from the
                // density, vol ≈ ρ0/ρ - 1 (plane strain: ε_zz = 0).
                let g2 = 2.0 * self.material.shear_modulus();
                (0..p.len())
                    .map(|i| {
                        let vol = self.rho0 / p.density[i] - 1.0;
                        let e = self.state[i] * (1.0 / g2);
                        SymTensor2::new(e.xx + vol / 3.0, e.yy + vol / 3.0, e.xy, 0.0)
                    })
                    .collect()
            }
        }
    }

    fn strain_energy(&self, p: &Particles) -> f64 {
        match self.opts.stress {
            UlStress::TotalStrain => parallel::sum_of(p.len(), |i| {
                p.mass[i] / p.density[i] * self.material.energy_density(&self.state[i])
            }),
            UlStress::EosDeviator => {
                let (k, g) = (self.material.bulk_modulus(), self.material.shear_modulus());
                parallel::sum_of(p.len(), |i| {
                    let pr = self.eos.pressure(p.density[i]);
                    let s = self.state[i];
                    p.mass[i] / p.density[i] * (pr * pr / (2.0 * k) + s.double_dot(&s) / (4.0 * g))
                })
            }
        }
    }

    fn stiffness_action(&mut self, p: &Particles, u: &[DVec2], acc: &mut [DVec2]) {
        let mut sigma = vec![SymTensor2::ZERO; p.len()];
        let this = &*self;
        parallel::fill(&mut sigma, |i| {
            let e = SymTensor2::from_mat2_sym(this.gradient_of(u, i), 0.0);
            this.material.stress(&e)
        });
        parallel::fill(acc, |i| this.divergence_of(p, &sigma, i));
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
        if self.springs.is_some() {
            return &self.neighbours;
        }
        self.compact.get_or_init(|| {
            let n = self.row_end.len();
            let mut list = NeighbourList {
                offsets: Vec::with_capacity(n + 1),
                indices: Vec::new(),
            };
            list.offsets.push(0);
            for i in 0..n {
                list.indices
                    .extend_from_slice(&self.neighbours.indices[self.row(i)]);
                list.offsets.push(list.indices.len());
            }
            list
        })
    }
}

/// The force pass as a [`lanes::Rows`] kernel.
struct ForceRows<'a, K, C, S, D, E> {
    solver: &'a UpdatedLagrangianSolver<K, C, S, D, E>,
    p: &'a Particles,
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, E: EquationOfState> lanes::Rows
    for ForceRows<'_, K, C, S, D, E>
{
    type Out<'a> = &'a mut [DVec2];
    type Ret = ();

    #[inline(always)]
    fn rows(&self, first: usize, out: &mut [DVec2], build: lanes::Build) {
        let wide = build.wide() && self.solver.lanes_fit(self.p);
        for (o, i) in out.iter_mut().zip(first..) {
            *o = self.solver.force_row(self.p, i, wide);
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
struct RatesRows<'a, K, C, S, D, E> {
    solver: &'a UpdatedLagrangianSolver<K, C, S, D, E>,
    p: &'a Particles,
    rows: &'a SharedRows<'a>,
    pack: bool,
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, E: EquationOfState> lanes::Rows
    for RatesRows<'_, K, C, S, D, E>
{
    type Out<'a> = RatesOut<'a>;
    type Ret = ();

    #[inline(always)]
    fn rows(&self, first: usize, mut out: RatesOut<'_>, build: lanes::Build) {
        let wide = build.wide() && self.solver.lanes_fit(self.p);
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

#[cfg(test)]
mod tests {
    use super::super::test_block::{concrete_block, concrete_parts};
    use super::*;
    use crate::damage::{FractureMaterial, Kurumatani, NoDamage};
    use crate::kernel::CubicSpline;
    use crate::material::LinearElastic;
    use crate::neighbour::CellGrid;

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
            assert_eq!(bits(*a), bits(s.force_row(&p, i, false)), "particle {i}");
        }
        s.compute_rates(&p).unwrap();
        assert!(s.grad_v.iter().any(|g| g.x_axis.x != 0.0));
        let m = |m: DMat2| m.to_cols_array().map(f64::to_bits);
        for i in 0..p.len() {
            let (g, d, x) = s.rate_sums(&p, i, s.row_pairs(i), false);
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
}
