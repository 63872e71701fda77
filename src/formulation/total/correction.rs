//! The total-Lagrangian kernel correction and pair weights: the corrected
//! reference gradients `B_i`, recomputed where bonds weakened, and the
//! per-pair terms the lane passes read.

use super::*;

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore>
    TotalLagrangianSolver<K, C, S, D, BS>
{
    /// Interaction factor of reference pair `k` (1 without bonds).
    #[inline]
    pub(super) fn weight(&self, k: usize) -> f64 {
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
    pub(super) fn update_correction(&mut self, p: &Particles) {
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
    pub(super) fn correction_row(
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
    pub(super) fn closure_terms(&self, k: usize) -> DVec2 {
        match &self.springs {
            // `closure_pair`'s factor `(1 - f) M dx`, as it rounds it.
            Some(s) if s.factor(k) < 1.0 => DVec2::new(
                (1.0 - s.factor(k)) * self.p_wave_modulus * self.dx,
                s.reference_length(k),
            ),
            _ => DVec2::ZERO,
        }
    }
}
