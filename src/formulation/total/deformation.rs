//! The total-Lagrangian deformation pass: deformation gradient, damage
//! and stress of every particle, written once over lanes, and the bond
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
        let mut slip = std::mem::take(&mut self.slip);
        let mut changed = std::mem::take(&mut self.damage_changed);
        let kernel = UpdateRows { solver: &*self, p };
        let n = f.len();
        let [pa, pb, pc, pd] = &mut piola_b.e;
        let (f_s, kappa_s, damage_s, dissipated_s, slip_s, changed_s) = (
            SharedSlice::new(&mut f),
            SharedSlice::new(&mut kappa),
            SharedSlice::new(&mut damage),
            SharedSlice::new(&mut dissipated),
            SharedSlice::new(&mut slip),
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
                        slip: slip_s.range_mut(rows.clone()),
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
        self.slip = slip;
        self.damage_changed = changed;
        count
    }

    /// [`Self::update_particles`] for rows `first..` (as many as `out`
    /// holds): in a wide `build`, full blocks four lanes at a time, the
    /// other rows one lane each. Returns how many particles' damage
    /// changed and whether every `P` and `F` is finite with `det F ≠ 0`.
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
            let full = i0 / lanes::LANES < self.lanes.blocks() && r + lanes::LANES <= n;
            #[cfg(target_arch = "x86_64")]
            if let (true, Some(cap)) = (wide && full, build.avx2()) {
                // Four lanes: eight (two blocks at once) gained nothing here,
                // where the per-row stress update outweighs the pair sums.
                let b = i0 / lanes::LANES;
                let rows = Quads::new(cap, &self.lanes, &self.grad_cv_lanes, b);
                let (ch, ok) = self.update_lanes::<_, DAMP>(p, i0, rows, &mut out, r);
                count += ch;
                finite &= ok;
                r += lanes::LANES;
                continue;
            }
            let _ = (wide, full);
            let rows = Row::new(&self.neighbours, &self.grad_cv, i0);
            let (ch, ok) = self.update_lanes::<_, DAMP>(p, i0, rows, &mut out, r);
            count += ch;
            finite &= ok;
            r += 1;
        }
        (count, finite)
    }

    /// Whether the particle arrays and the displacement columns have the
    /// length the lane table was built for, which the unchecked loads of
    /// the wide passes rely on, and the particles are few enough for the
    /// gathers of vectors (below 2³⁰: their indices are doubled as `i32`).
    #[inline]
    pub(super) fn lanes_fit(&self, p: &Particles) -> bool {
        let n = self.reference.len();
        n < 1 << 30
            && p.position.len() == n
            && p.velocity.len() == n
            && p.density.len() == n
            && self.displacement.len() == n
    }

    /// Deformation gradient, damage and Piola stress of the rows `i0..` of
    /// `rows`, one lane per row (rows `r..` of `out`). Returns how many of
    /// the particles' damage changed, and whether every `P` and `F` is
    /// finite with `det F ≠ 0`.
    #[inline(always)]
    fn update_lanes<R: LaneRows, const DAMP: bool>(
        &self,
        p: &Particles,
        i0: usize,
        rows: R,
        out: &mut UpdateOut<'_>,
        r: usize,
    ) -> (usize, bool) {
        let (m, n) = self.deformation_lanes::<_, DAMP>(p, i0, rows);
        let grads = (LaneMat2::from_entries(m), LaneMat2::from_entries(n));
        self.stress_lanes::<_, DAMP>(p, i0, grads, out, r)
    }

    /// `F - I = Σ_j V0_j (u_j - u_i) ⊗ B_iᵀ ∇W_ij` (with `u = x - X`,
    /// which avoids the round-off of subtracting nearly equal positions
    /// twice) and, if `DAMP`, `Ḟ = Σ_j V0_j (v_j - v_i) ⊗ B_iᵀ ∇W_ij` (zero
    /// otherwise) of the rows `i0..` of `rows`, one lane per row: the
    /// entries `[xx, xy, yx, yy]` of each.
    #[inline(always)]
    pub(super) fn deformation_lanes<R: LaneRows, const DAMP: bool>(
        &self,
        p: &Particles,
        i0: usize,
        rows: R,
    ) -> ([R::V; 4], [R::V; 4]) {
        type V<R> = <R as LaneRows>::V;
        let cap = rows.cap();
        let (u, v) = (self.displacement.columns(), &p.velocity[..]);
        debug_assert!(i0 + V::<R>::N <= u.len());
        // SAFETY: rows `i0..i0 + N` are below the particle count, the
        // length of the columns and of the velocities (`lanes_fit`; the
        // one-lane loads check their bounds).
        let (uix, uiy, (vix, viy)) = unsafe {
            (
                V::<R>::load_unchecked(cap, &u.x, i0),
                V::<R>::load_unchecked(cap, &u.y, i0),
                V::<R>::load_pairs_unchecked(cap, v, i0),
            )
        };
        let z = V::<R>::zero(cap);
        let (mut m, mut n) = ([z; 4], [z; 4]);
        for s in 0..rows.len() {
            // SAFETY: `s < len()`.
            let (j, gx, gy) = unsafe { rows.slot(s) };
            // SAFETY: every neighbour is below the particle count, the
            // length of every column (`lanes_fit`).
            let ((ujx, ujy), (vjx, vjy)) = unsafe {
                let vj = if DAMP { j.load_pairs(v) } else { (z, z) };
                (j.load_columns(u), vj)
            };
            // a ⊗ g = [a g.x | a g.y] with a = u_j - u_i, added entry by
            // entry with fused multiply–adds.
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

    /// Damage and Piola stress of the rows `i0..i0 + N` (rows `r..r + N`
    /// of `out`) from their `F - I = g` and `Ḟ = g_dot` (zero unless
    /// `DAMP`), one lane per row: `F = I + g`; the strain (small, or
    /// Green–Lagrange `E = ½ (Fᵀ F - I)`); the damage update where the
    /// strain raises the history; `S = (1 - D) [C : ε + β C : ε̇]`
    /// (secant damage, with the damaged stiffness in the damping); `P = S`
    /// or `F S`; stored as `P Bᵀ`. Returns how many of the particles'
    /// damage changed, and whether every `P` and `F` is finite with
    /// `det F ≠ 0`.
    #[inline(always)]
    fn stress_lanes<V: Lanes, const DAMP: bool>(
        &self,
        p: &Particles,
        i0: usize,
        (g, g_dot): (LaneMat2<V>, LaneMat2<V>),
        out: &mut UpdateOut<'_>,
        r: usize,
    ) -> (usize, bool) {
        let n = V::N;
        #[cfg(test)]
        if n > 1 {
            self.lane_rows[0].add(n);
        }
        let cap = g.xx.cap();
        let eye = LaneMat2::identity(cap);
        let f = eye.add(&g);
        // F is kept in a local and stored once: reading it back through
        // the output made the compiler reload it with loads that straddle
        // its stores, which stalls store forwarding.
        f.store(&mut out.f[r..r + n]);
        let green = matches!(self.opts.strain, StrainMeasure::GreenLagrange);
        let strain = if green {
            f.transpose()
                .mul(&f)
                .sub(&eye)
                .scale(V::splat(cap, 0.5))
                .symmetric_part()
        } else {
            f.sub(&eye).symmetric_part()
        };
        let mut count = 0;
        out.changed[r..r + n].fill(false);
        let one = V::splat(cap, 1.0);
        // A block none of whose particles may be damaged skips the test
        // (which would pass to no effect there).
        let damageable = match &self.block_can_damage {
            Some(c) if n == lanes::LANES => c[i0 / lanes::LANES],
            _ => true,
        };
        let keep = if D::ACTIVE && damageable {
            // The damage test for the rows at once, then the update where
            // it passes.
            let e = [
                lanes_of(strain[0]),
                lanes_of(strain[1]),
                lanes_of(strain[2]),
            ];
            let strain_of = |l: usize| SymTensor2::new(e[0][l], e[1][l], e[2][l], 0.0);
            let grows = self.grows::<V>(e, &out.kappa[r..r + n]);
            for l in (0..n).filter(|&l| grows[l]) {
                let (i, row) = (i0 + l, r + l);
                if self.can_damage.as_ref().is_none_or(|c| c[i]) {
                    let changed = grow_damage(
                        &self.law,
                        &self.material,
                        self.split,
                        &strain_of(l),
                        (i, self.damage_dt),
                        p.volume[i],
                        &mut out.kappa[row],
                        &mut out.damage[row],
                        &mut out.dissipated[row],
                    );
                    out.changed[row] = changed;
                    count += usize::from(changed);
                }
            }
            // SAFETY: `r + N <= out.damage.len()`, as for `out.f` above.
            one - unsafe { V::load_unchecked(cap, out.damage, r) }
        } else if D::ACTIVE {
            // SAFETY: as above.
            one - unsafe { V::load_unchecked(cap, out.damage, r) }
        } else {
            one - V::zero(cap)
        };
        // A split by parts degrades by its own rule, lane by lane, where
        // a row is damaged (undamaged, it is the material's stress).
        let by_parts =
            D::ACTIVE && self.split.by_parts() && out.damage[r..r + n].iter().any(|&d| d != 0.0);
        let mut s = if by_parts {
            let det_f = green.then(|| lanes_of(f.determinant()));
            self.sliding_split_stress(p, i0, strain, det_f, out, r)
        } else {
            let [sxx, syy, sxy] = self.material_stress(strain);
            if D::ACTIVE {
                LaneMat2::symmetric(sxx * keep, syy * keep, sxy * keep)
            } else {
                LaneMat2::symmetric(sxx, syy, sxy)
            }
        };
        if DAMP {
            let rate = if green {
                g_dot.transpose().mul(&f).symmetric_part()
            } else {
                g_dot.symmetric_part()
            };
            let damping = if by_parts {
                self.split_stress(rate, &out.damage[r..r + n], self.beta)
            } else {
                let [rxx, ryy, rxy] = self.material_stress(rate);
                let bk = V::splat(cap, self.beta) * keep;
                LaneMat2::symmetric(rxx, ryy, rxy).scale(bk)
            };
            s = s.add(&damping);
        }
        let pk = if green { f.mul(&s) } else { s };
        // SAFETY: rows `i0..i0 + N` are below the particle count, the
        // length of `b` (the one-lane load checks it).
        let bt = unsafe { LaneMat2::<V>::load_unchecked(cap, &self.b, i0) }.transpose();
        pk.mul(&bt).store_columns(&mut out.piola_b, r);
        let finite = V::all_finite(&pk.entries())
            && V::all_finite(&f.entries())
            && f.determinant().all_non_zero();
        (count, finite)
    }

    /// Whether each lane's in-plane strain (`[xx, yy, xy]`, lane by lane;
    /// `zz` from the plane condition) raises its history `kappa`:
    /// `DamageLaw::exceeds` of the material's full strain, four at a time
    /// through the `_x4` forms where there are four lanes.
    #[inline(always)]
    fn grows<V: Lanes>(&self, e: [[f64; 8]; 3], kappa: &[f64]) -> [bool; 8] {
        let mut out = [false; 8];
        if V::N == 4 {
            let four = e.map(|c| [c[0], c[1], c[2], c[3]]);
            let full = self.material.full_strain_x4(four);
            let k = [kappa[0], kappa[1], kappa[2], kappa[3]];
            out[..4].copy_from_slice(&self.law.exceeds_x4(full, k));
        } else {
            for l in 0..V::N {
                let strain = SymTensor2::new(e[0][l], e[1][l], e[2][l], 0.0);
                out[l] = self
                    .law
                    .exceeds(&self.material.full_strain(&strain), kappa[l]);
            }
        }
        out
    }

    /// The material's in-plane stress `[xx, yy, xy]` (Pa) for in-plane
    /// strains `[xx, yy, xy]` with `zz = 0`, one lane per strain, each
    /// exactly `Constitutive::stress` of its strain (four at a time
    /// through [`Constitutive::in_plane_stress_x4`] where there are four
    /// lanes).
    #[inline(always)]
    fn material_stress<V: Lanes>(&self, e: [V; 3]) -> [V; 3] {
        let cap = e[0].cap();
        // Entry by entry, not through `map`, whose closure would be
        // compiled without the wide build's instructions.
        let e = [lanes_of(e[0]), lanes_of(e[1]), lanes_of(e[2])];
        if V::N == 4 {
            let s = (self.material).in_plane_stress_x4(e.map(|c| [c[0], c[1], c[2], c[3]]));
            [
                V::from_fn(cap, |l| s[0][l]),
                V::from_fn(cap, |l| s[1][l]),
                V::from_fn(cap, |l| s[2][l]),
            ]
        } else {
            let s: [SymTensor2; 8] = std::array::from_fn(|l| {
                let strain = SymTensor2::new(e[0][l], e[1][l], e[2][l], 0.0);
                match l < V::N {
                    true => self.material.stress(&strain),
                    false => SymTensor2::new(0.0, 0.0, 0.0, 0.0),
                }
            });
            [
                V::from_fn(cap, |l| s[l].xx),
                V::from_fn(cap, |l| s[l].yy),
                V::from_fn(cap, |l| s[l].xy),
            ]
        }
    }

    /// `scale` times the stress split's degraded in-plane stress
    /// ([`StressSplit::stress`]) of the in-plane strains `e` (`[xx, yy,
    /// xy]`, one lane per row) at the rows' damage `damage`.
    #[inline(always)]
    fn split_stress<V: Lanes>(&self, e: [V; 3], damage: &[f64], scale: f64) -> LaneMat2<V> {
        lane_tensors(e, |l, strain| {
            self.split.stress(&self.material, strain, damage[l]) * scale
        })
    }

    /// The stress split's degraded in-plane stress with the rubble's shear
    /// ([`StressSplit::sliding_stress`]) of the in-plane strains `e` of
    /// the rows `i0..i0 + N` (rows `r..` of `out`): their slip moves, and
    /// the energy it dissipates (J/m, times the reference volume) is added
    /// to theirs. With the rows' `det F` (`det_f`, for Green–Lagrange
    /// strain), a damaged row's split reads [`split_strain`].
    #[inline(always)]
    fn sliding_split_stress<V: Lanes>(
        &self,
        p: &Particles,
        i0: usize,
        e: [V; 3],
        det_f: Option<[f64; 8]>,
        out: &mut UpdateOut<'_>,
        r: usize,
    ) -> LaneMat2<V> {
        lane_tensors(e, |l, strain| {
            let (d, slip) = (out.damage[r + l], &mut out.slip[r + l]);
            let strain = match det_f {
                Some(j) if d != 0.0 => split_strain(j[l], strain),
                _ => *strain,
            };
            let (s, w) = (self.split).sliding_stress(&self.material, &strain, d, slip);
            out.dissipated[r + l] += w * p.volume[i0 + l];
            s
        })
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

    /// New bond factors from the damage of the particles that changed (and,
    /// under a rule that reads it, from the bonds' stretch at the
    /// positions `p`); the particles whose factors changed get their
    /// correction recomputed before the next force evaluation.
    pub(super) fn update_bonds(&mut self, p: &Particles) {
        if let Some(s) = &mut self.springs {
            let changed = &mut self.changed_rows;
            set_indices(&self.damage_changed, changed);
            // Rows already stale (all of them, after a restore) are
            // recomputed anyway; only the newly touched are listed.
            s.update_around(&self.history.damage, changed, &mut self.stale_rows);
            if self.reads_stretch {
                let threshold = self.law.threshold();
                s.update_stretch(&p.position, threshold, &mut self.stale_rows);
                self.stale_rows.sort_unstable();
                self.stale_rows.dedup();
            }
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

/// The Green–Lagrange strain `E` of a particle with `det F = det_f` as a
/// stress split reads it: `E + ½ (det F − 1 − tr E) I` (in-plane `I`,
/// `zz` kept), whose in-plane trace is the exact area change `det F − 1`.
/// `tr E` alone counts the second-order term of a shear as dilation (a
/// simple shear `γ` has `tr E = γ²/2` at `det F = 1`): a damaged band
/// sliding by a few per cent would read as opened and lose its pressure
/// and friction. Both agree to first order, and exactly in a pure
/// dilation, where `tr E = det F − 1` (plane strain).
#[inline(always)]
pub(super) fn split_strain(det_f: f64, e: &SymTensor2) -> SymTensor2 {
    let shift = (det_f - 1.0 - e.xx - e.yy) * 0.5;
    SymTensor2::new(e.xx + shift, e.yy + shift, e.xy, e.zz)
}

/// The in-plane stresses `stress(l, ε_l)` of the in-plane strains `e`
/// (`[xx, yy, xy]`, one lane per row; `zz = 0`), as lanes.
#[inline(always)]
fn lane_tensors<V: Lanes>(
    e: [V; 3],
    mut stress: impl FnMut(usize, &SymTensor2) -> SymTensor2,
) -> LaneMat2<V> {
    let cap = e[0].cap();
    let e = [lanes_of(e[0]), lanes_of(e[1]), lanes_of(e[2])];
    let mut s = [SymTensor2::ZERO; 8];
    for (l, sl) in s.iter_mut().enumerate().take(V::N) {
        *sl = stress(l, &SymTensor2::new(e[0][l], e[1][l], e[2][l], 0.0));
    }
    LaneMat2::symmetric(
        V::from_fn(cap, |l| s[l].xx),
        V::from_fn(cap, |l| s[l].yy),
        V::from_fn(cap, |l| s[l].xy),
    )
}

/// The lanes of `v`, the first `N` of eight entries.
#[inline(always)]
fn lanes_of<V: Lanes>(v: V) -> [f64; 8] {
    let mut out = [0.0; 8];
    v.store(&mut out);
    out
}
