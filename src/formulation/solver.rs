//! The traits of a solver ready to run, in three parts: the forces of a
//! step, its state in and out (for multi-stage integrators and
//! checkpoints), and what it reports. [`Formulation`] is all three; every
//! type that implements the parts is one.
//!
//! A step calls [`Forces::compute_rates`] (pass A: gradients and rates
//! from the current positions and velocities), [`Forces::advance`]
//! (internal state forward by `dt` with those rates) and
//! [`Forces::accelerations`] (pass B: forces from the current state). The
//! displacement columns' lending ([`Forces::lend_displacement_columns`])
//! is the integrator's: a formulation only answers it.

use super::{ArtificialViscosity, DisplacementColumns};
use crate::bonds::BondStore;
use crate::damage::DamageHistory;
use crate::error::Result;
use crate::neighbour::NeighbourList;
use crate::particles::Particles;
use crate::tensor::SymTensor2;
use glam::{DMat2, DVec2};

/// The forces of a step: the two passes, the state advance between them,
/// and the quantities the time-step limit reads.
pub trait Forces: Send + Sync {
    /// Pass A: velocity gradients and the rates of the internal state at the
    /// current positions and velocities.
    fn compute_rates(&mut self, particles: &Particles) -> Result<()>;

    /// Advances the internal state (and the particle densities, where the
    /// formulation evolves them) by `dt` (s) with the last computed rates.
    fn advance(&mut self, dt: f64, particles: &mut Particles);

    /// Pass B: accelerations (m/s²) from internal forces at the current
    /// state, written to `acc` (body forces and damping are added by the
    /// caller).
    fn accelerations(&mut self, particles: &Particles, acc: &mut [DVec2]);

    /// Velocity correction (m/s) added to the drift of positions (XSPH),
    /// from the last [`Forces::compute_rates`]; `None` when off.
    fn drift_correction(&self) -> Option<&[DVec2]> {
        None
    }

    /// Lends the formulation's columns of the particles' displacements to
    /// the integrator, whose pass that moves the particles then fills them
    /// (see [`DisplacementColumns`]); `None` (the default) where the
    /// formulation keeps none. The columns come back through
    /// [`Forces::return_displacement_columns`] before the next
    /// [`Forces::accelerations`].
    fn lend_displacement_columns(&mut self) -> Option<DisplacementColumns> {
        None
    }

    /// Takes back columns lent by
    /// [`Forces::lend_displacement_columns`]. `current`: they hold
    /// the displacements of the positions that the next
    /// [`Forces::accelerations`] is given (the integrator moved the
    /// particles no further since it filled them, and only the
    /// formulation's own [`Forces::advance`] ran in between).
    fn return_displacement_columns(&mut self, columns: DisplacementColumns, current: bool) {
        let _ = (columns, current);
    }

    /// The linearised elastic operator at the reference state: writes the
    /// accelerations `-M⁻¹ K u` (m/s²) for a small displacement field `u` (m),
    /// with no viscosity or damping. Used to find the highest natural
    /// frequency for the stable time step.
    fn stiffness_action(&mut self, particles: &Particles, u: &[DVec2], acc: &mut [DVec2]);

    /// Smoothing length `h` (m).
    fn smoothing_length(&self) -> f64;

    /// Speed of in-plane longitudinal waves (m/s).
    fn wave_speed(&self) -> f64;

    /// Artificial viscosity, if any (for the time-step limit).
    fn viscosity(&self) -> Option<ArtificialViscosity>;

    /// Stiffness-proportional damping `β` (s).
    fn stiffness_damping(&self) -> f64;

    /// Changes the stiffness-proportional damping `β` (s) (static
    /// relaxation runs without it, at the larger step it allows).
    fn set_stiffness_damping(&mut self, beta: f64);

    /// The neighbour lists the formulation currently uses.
    fn neighbours(&self) -> &NeighbourList;
}

/// The internal state in and out: a copy for multi-stage integrators, and
/// the checkpoint that continues a run bitwise.
pub trait StateIo {
    /// A copy of the internal state, for multi-stage integrators.
    type Saved: Clone + Send + Sync;

    /// Saves the internal state (including any state it keeps in
    /// `particles`, such as density).
    fn save(&self, particles: &Particles) -> Self::Saved;

    /// Restores a state saved by [`StateIo::save`].
    fn restore(&mut self, saved: &Self::Saved, particles: &mut Particles);

    /// The evolving internal state, for a checkpoint: together with the
    /// particles and the integrator's state it continues a run bitwise.
    fn checkpoint(&self) -> serde_json::Value;

    /// Restores a state written by [`StateIo::checkpoint`] into a
    /// solver built for the same scene.
    fn restore_checkpoint(&mut self, state: &serde_json::Value) -> Result<()>;
}

/// What a solver reports: its name, stress, strain, energy, damage and
/// bonds.
pub trait Diagnostics {
    /// The bond store of a damaging solver ([`crate::bonds::PseudoSprings`]
    /// unless chosen otherwise).
    type Bonds: BondStore;

    /// Short name for reports (`"updated-lagrangian"`, ...).
    fn name(&self) -> &'static str;

    /// Cauchy stress (Pa) of each particle at the last
    /// [`Forces::accelerations`], damping stress excluded.
    fn stress(&self) -> &[SymTensor2];

    /// Whether every stress of the last [`Forces::accelerations`] is
    /// finite, where the formulation tracks that in its own passes
    /// (`None`: the caller reads [`Diagnostics::stress`]). Lets the
    /// per-step stability check skip the stresses of a formulation that
    /// computes them only on request.
    fn stress_is_finite(&self) -> Option<bool> {
        None
    }

    /// Small strain of each particle (dimensionless).
    fn strain(&self, particles: &Particles) -> Vec<SymTensor2>;

    /// Elastic strain energy (J per metre of thickness).
    fn strain_energy(&self, particles: &Particles) -> f64;

    /// Damage state, where a damage law is active.
    fn damage(&self) -> Option<&DamageHistory> {
        None
    }

    /// The bonds, where a damage law is active (or cracks are pre-cut).
    fn bonds(&self) -> Option<&Self::Bonds> {
        None
    }

    /// Each particle's kernel-gradient correction matrix (dimensionless;
    /// `B_i` or `L_i` of docs/physics.md) as the last force evaluation
    /// used it, where the formulation corrects its gradients (`None`
    /// otherwise). Its largest singular value says how much it amplifies
    /// a gradient: about 1 in whole material, far more for a particle
    /// whose bonds in some direction are nearly all cut.
    fn kernel_corrections(&self) -> Option<&[DMat2]> {
        None
    }
}

/// A formulation ready to run: its forces ([`Forces`]), its state in and
/// out ([`StateIo`]) and its reports ([`Diagnostics`]). Implemented for
/// every type that has the three parts.
pub trait Formulation: Forces + StateIo + Diagnostics {}

impl<T: Forces + StateIo + Diagnostics + ?Sized> Formulation for T {}
