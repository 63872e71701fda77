//! The updated-Lagrangian solver as a [`Formulation`]: rates, state
//! advance, accelerations, checkpoint state and diagnostics.

use super::*;

impl<
        K: Kernel,
        C: Constitutive,
        S: NeighbourSearch,
        D: DamageLaw,
        E: EquationOfState,
        BS: BondStore,
    > Forces for UpdatedLagrangianSolver<K, C, S, D, E, BS>
{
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
        self.rates_pass(p, pack);
        Ok(())
    }

    fn advance(&mut self, dt: f64, p: &mut Particles) {
        use rayon::prelude::*;
        // A rate law's damage advances by this step at the next force
        // evaluation.
        self.damage_dt = dt;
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
            // A second evaluation without a step between adds no rate
            // damage.
            self.damage_dt = 0.0;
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
                *s = this.elastic_stress(i, rho);
                let total = if beta > 0.0 {
                    *s + this.damping_stress(i) * beta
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
        // The energy rates are written only with the energy equation.
        let mut de = std::mem::take(&mut self.energy_rate);
        de.fill(0.0);
        let energy = self.opts.energy_equation.then_some(&mut de[..]);
        let this = &*self;
        lanes::for_each_chunk_with(acc, energy, &ForceRows { solver: this, p }, this.build);
        self.energy_rate = de;
    }

    fn drift_correction(&self) -> Option<&[DVec2]> {
        self.opts.xsph.map(|_| self.xsph.as_slice())
    }

    fn stiffness_action(&mut self, p: &Particles, u: &[DVec2], acc: &mut [DVec2]) {
        // The passes of a step, on the pairs as they are: the rates pass
        // at velocities `u` gives ∇u, and the force pass, without
        // viscosity, artificial stress or energy, the divergence of
        // C : sym(∇u). Everything they overwrite is put back.
        let mut q = p.clone();
        q.velocity = u.to_vec();
        let rates = (
            self.grad_v.clone(),
            self.density_rate.clone(),
            self.xsph.clone(),
            self.state_rate.clone(),
        );
        self.rates_pass(&q, false);
        let mut sigma = vec![SymTensor2::ZERO; p.len()];
        let this = &*self;
        parallel::fill(&mut sigma, |i| {
            let e = SymTensor2::from_mat2_sym(this.grad_v[i], 0.0);
            let rho = p.density[i];
            // Divided by ρ², as the force pass reads the stress.
            this.material.stress(&e) * (1.0 / (rho * rho))
        });
        let stress_total = std::mem::replace(&mut self.stress_total, sigma);
        let opts = self.opts.clone();
        self.opts.viscosity = None;
        self.opts.artificial_stress = None;
        self.opts.energy_equation = false;
        let this = &*self;
        lanes::for_each_chunk_with::<_, f64, _>(
            acc,
            None,
            &ForceRows {
                solver: this,
                p: &q,
            },
            this.build,
        );
        self.opts = opts;
        self.stress_total = stress_total;
        (self.grad_v, self.density_rate, self.xsph, self.state_rate) = rates;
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

impl<
        K: Kernel,
        C: Constitutive,
        S: NeighbourSearch,
        D: DamageLaw,
        E: EquationOfState,
        BS: BondStore,
    > StateIo for UpdatedLagrangianSolver<K, C, S, D, E, BS>
{
    type Saved = UlSaved;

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
        use crate::formulation::from_checkpoint;
        let state: Vec<SymTensor2> = from_checkpoint(st, "state")?;
        let energy: Vec<f64> = from_checkpoint(st, "energy")?;
        let energy_rate: Vec<f64> = from_checkpoint(st, "energy_rate")?;
        let xsph: Vec<DVec2> = from_checkpoint(st, "xsph")?;
        let history: DamageHistory = from_checkpoint(st, "history")?;
        let springs: Option<BS> = from_checkpoint(st, "springs")?;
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
        crate::formulation::check_springs_state(springs.as_ref(), self.springs.as_ref())?;
        self.state = state;
        self.energy = energy;
        self.energy_rate = energy_rate;
        self.xsph = xsph;
        self.history = history;
        self.springs = springs;
        Ok(())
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
}

impl<
        K: Kernel,
        C: Constitutive,
        S: NeighbourSearch,
        D: DamageLaw,
        E: EquationOfState,
        BS: BondStore,
    > Diagnostics for UpdatedLagrangianSolver<K, C, S, D, E, BS>
{
    type Bonds = BS;

    fn name(&self) -> &'static str {
        "updated-lagrangian"
    }

    fn damage(&self) -> Option<&DamageHistory> {
        D::ACTIVE.then_some(&self.history)
    }

    fn bonds(&self) -> Option<&BS> {
        self.springs.as_ref()
    }

    fn kernel_corrections(&self) -> Option<&[DMat2]> {
        self.opts.kernel_correction.then_some(&self.correction[..])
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
    /// The rates pass over every row: velocity gradients, density rates,
    /// XSPH and the state rates at `p`; with `pack`, each row's pairs
    /// inside the support are packed first.
    fn rates_pass(&mut self, p: &Particles, pack: bool) {
        use rayon::prelude::*;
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
    }
}
