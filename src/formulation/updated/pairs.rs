//! The updated-Lagrangian pair lists: the Verlet list and its refresh,
//! the pairs inside the kernel support packed per row, and their
//! per-pair geometry.

use super::*;

impl<
        K: Kernel,
        C: Constitutive,
        S: NeighbourSearch,
        D: DamageLaw,
        E: EquationOfState,
        BS: BondStore,
    > UpdatedLagrangianSolver<K, C, S, D, E, BS>
{
    /// Kernel values and gradients of every neighbour pair at the current
    /// positions, computed once and read by every pair loop of the step.
    pub(super) fn update_pairs(&mut self, p: &Particles) {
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
    pub(super) fn take_inside_support(&mut self, p: &Particles) {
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
    pub(super) fn prepare_rows(&mut self) {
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
    pub(super) fn take_pair_arrays(&mut self) -> PairArrays {
        PairArrays {
            idx: std::mem::take(&mut self.neighbours.indices),
            grad: std::mem::take(&mut self.pair_grad),
            w: std::mem::take(&mut self.pair_w),
            row_end: std::mem::take(&mut self.row_end),
        }
    }

    /// Puts back what [`Self::take_pair_arrays`] took; the plain list of
    /// [`Forces::neighbours`] is then out of date.
    pub(super) fn put_pair_arrays(&mut self, a: PairArrays) {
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
    pub(super) fn pack_row(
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
    pub(super) fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.neighbours.offsets[i]..self.row_end[i]
    }

    /// The pairs of particle `i` with their kernel gradients and values.
    #[cfg(test)]
    pub(super) fn row_pairs(&self, i: usize) -> RowPairs<'_> {
        let r = self.row(i);
        RowPairs {
            idx: &self.neighbours.indices[r.clone()],
            grad: &self.pair_grad[r.clone()],
            w: &self.pair_w[r.clone()],
            first: r.start,
        }
    }
}
