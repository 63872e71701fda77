//! The particles' displacements in columns, for the vectorised passes of a
//! formulation, filled by the pass that moves the particles.
//!
//! The total-Lagrangian lane passes read each particle's displacement
//! `x - X` component by component (see `columns.rs`). Computing them from
//! [`Particles`] is a pass over every particle of its own, with a wait for
//! every thread at its end. The leapfrog's closing pass writes the new
//! positions anyway, so it writes the displacements too, while the rows
//! are in cache, and the formulation skips its pass.

use crate::columns::VectorColumns;
use crate::parallel::{self, SharedSlice};
use crate::particles::Particles;
use glam::DVec2;
use std::ops::Range;
use std::sync::Arc;

/// Every particle's displacement from its reference position (m), the x
/// and y components each in an array of their own (structure of arrays),
/// as a formulation's vectorised passes read them.
///
/// A formulation that keeps them lends them to the integrator
/// ([`Forces::lend_displacement_columns`](super::Forces::lend_displacement_columns)),
/// whose pass that moves the particles fills them on its way; the
/// formulation then skips the pass that would compute them. The contents
/// are the formulation's business: this type has no public fields or
/// methods.
#[derive(Debug, Clone, Default)]
pub struct DisplacementColumns {
    /// The reference positions `X` (m).
    reference: Arc<[DVec2]>,
    /// `x - X` (m).
    columns: VectorColumns,
}

impl DisplacementColumns {
    /// Empty columns for displacements from `reference` (m).
    pub(crate) fn new(reference: Arc<[DVec2]>) -> Self {
        Self {
            reference,
            columns: VectorColumns::default(),
        }
    }

    /// The reference positions (m) the displacements are measured from.
    pub(crate) fn reference(&self) -> &Arc<[DVec2]> {
        &self.reference
    }

    /// Number of particles the columns hold (0 until filled).
    pub(crate) fn len(&self) -> usize {
        self.columns.len()
    }

    /// The displacements (m).
    #[inline(always)]
    pub(crate) fn columns(&self) -> &VectorColumns {
        &self.columns
    }

    /// A writer of the displacements of `n` particles, rows in disjoint
    /// ranges from parallel tasks; `None` unless `n` is the number of
    /// reference positions (the columns are then left empty).
    pub(crate) fn writer(&mut self, n: usize) -> Option<DisplacementWriter<'_>> {
        let fits = n == self.reference.len();
        let len = if fits { n } else { 0 };
        let c = &mut self.columns;
        c.x.resize(len, 0.0);
        c.y.resize(len, 0.0);
        fits.then(|| DisplacementWriter {
            reference: &self.reference,
            x: SharedSlice::new(&mut c.x),
            y: SharedSlice::new(&mut c.y),
        })
    }

    /// The displacements of the particles `p`, in one parallel pass;
    /// leaves the columns empty if `p` does not have as many particles as
    /// there are reference positions.
    pub(crate) fn copy_from(&mut self, p: &Particles) {
        let n = p.position.len();
        if let Some(w) = self.writer(n) {
            parallel::map_reduce_ranges(
                n,
                super::lanes::CHUNK,
                (),
                |at| {
                    let x = &p.position[at.clone()];
                    // SAFETY: each chunk index is visited once, and the
                    // chunks' ranges are disjoint.
                    unsafe { w.write(at, x) }
                },
                |(), ()| (),
            );
        }
    }
}

/// Writes rows of a [`DisplacementColumns`] from parallel tasks.
pub(crate) struct DisplacementWriter<'a> {
    reference: &'a [DVec2],
    x: SharedSlice<'a, f64>,
    y: SharedSlice<'a, f64>,
}

impl DisplacementWriter<'_> {
    /// The x and y columns of rows `at`, to be filled with the
    /// displacements from [`DisplacementColumns::reference`].
    ///
    /// # Safety
    /// No other call, from any thread, may write a row of `at` at the same
    /// time.
    #[inline]
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn rows_mut(&self, at: Range<usize>) -> (&mut [f64], &mut [f64]) {
        // SAFETY: the caller's contract (`range_mut` checks the bounds).
        unsafe { (self.x.range_mut(at.clone()), self.y.range_mut(at)) }
    }

    /// Rows `at` from their positions `x` (m), `at.len()` of them: `u = x
    /// - X`, as `DVec2` subtraction rounds it.
    ///
    /// # Safety
    /// No other call, from any thread, may write a row of `at` at the same
    /// time.
    #[inline]
    pub(crate) unsafe fn write(&self, at: Range<usize>, x: &[DVec2]) {
        // SAFETY: the caller's contract.
        let (ux, uy) = unsafe { self.rows_mut(at.clone()) };
        let x0 = &self.reference[at];
        // A plain zipped loop over the rows: no bounds checks.
        let u = ux.iter_mut().zip(uy.iter_mut());
        for ((ux, uy), (&xi, &x0)) in u.zip(x.iter().zip(x0)) {
            let ui = xi - x0;
            (*ux, *uy) = (ui.x, ui.y);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moved(n: usize) -> Particles {
        let mut p = Particles::default();
        for i in 0..n {
            let s = i as f64;
            p.position.push(DVec2::new(
                0.5 * s + 1e-3 * s.sin(),
                -0.25 * s + 1e-4 * s.cos(),
            ));
            p.velocity.push(DVec2::new(s.cos(), 2.0 * s.sin()));
        }
        p
    }

    #[test]
    fn the_columns_hold_each_component_of_the_displacement() {
        let n = 2500;
        let reference: Arc<[DVec2]> = (0..n)
            .map(|i| DVec2::new(0.5 * i as f64, -0.25 * i as f64))
            .collect();
        let p = moved(n);
        let mut c = DisplacementColumns::new(reference.clone());
        c.copy_from(&p);
        assert_eq!(c.len(), n);
        for i in 0..n {
            let u = p.position[i] - reference[i];
            assert_eq!((c.columns().x[i], c.columns().y[i]), (u.x, u.y));
        }
    }

    #[test]
    fn particles_of_another_count_leave_the_columns_empty() {
        let reference: Arc<[DVec2]> = vec![DVec2::ZERO; 10].into();
        let mut c = DisplacementColumns::new(reference);
        c.copy_from(&moved(10));
        assert_eq!(c.len(), 10);
        c.copy_from(&moved(11));
        assert_eq!(c.len(), 0);
        assert!(c.writer(9).is_none());
        assert!(DisplacementColumns::default().writer(1).is_none());
    }
}
