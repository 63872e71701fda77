//! The total-Lagrangian force pass: the pair sum of stress, viscosity and
//! crack closure (row by row and in lanes), with hourglass control and
//! contact on the row path.

use super::*;

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore>
    TotalLagrangianSolver<K, C, S, D, BS>
{
    /// Acceleration (m/s²) of particle `i` from the internal force, the
    /// viscosity, crack closure and contact, row by row.
    pub(super) fn force_row(&self, p: &Particles, i: usize) -> DVec2 {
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
    pub(super) fn closure_of(&self, p: &Particles, i: usize) -> DVec2 {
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
    pub(super) fn force_rows(
        &self,
        p: &Particles,
        first: usize,
        out: &mut [DVec2],
        build: lanes::Build,
    ) {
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
    pub(super) fn lanes_fit(&self, p: &Particles) -> bool {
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
    pub(super) fn force_lanes<R: LaneRows, const VISC: bool>(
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
