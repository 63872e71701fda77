//! The total-Lagrangian deformation pass: deformation gradient, damage
//! and stress of every particle (row by row and in lanes), and the bond
//! update that follows damage.

use super::*;

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore>
    TotalLagrangianSolver<K, C, S, D, BS>
{
    /// Deformation gradient, its rate, damage (when active), Piola and
    /// stress of every particle, in one parallel pass; returns the number
    /// of particles whose damage changed. Records whether every stress is
    /// finite (the Cauchy stress is then finite too, unless `det F = 0`,
    /// which is tested as well).
    pub(super) fn update_particles(&mut self, p: &Particles) -> usize {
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
    pub(super) fn update_rows<const DAMP: bool>(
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
    pub(super) fn update_row(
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
    pub(super) fn deformation_lanes<R: LaneRows, const DAMP: bool>(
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
    pub(super) fn stress_block<const DAMP: bool>(
        &self,
        p: &Particles,
        i0: usize,
        (g, g_dot): (Mat2x4, Mat2x4),
        out: &mut UpdateOut<'_>,
        r: usize,
    ) -> (usize, bool) {
        use crate::simd::F64x4;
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
    pub(super) fn stress_lanes(&self, e: [F64x4; 3]) -> [F64x4; 3] {
        let s = self.material.in_plane_stress_x4(e.map(F64x4::to_array));
        s.map(|c| F64x4::load(&c))
    }

    /// The strain measure of deformation gradient `f`.
    #[inline(always)]
    pub(super) fn strain_of(&self, f: DMat2) -> SymTensor2 {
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
    pub(super) fn update_bonds(&mut self) {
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

    pub(super) fn is_reference_pair(&self, i: usize, j: u32) -> bool {
        self.neighbours.neighbours(i).binary_search(&j).is_ok()
    }
}
