//! The SPH solver. One explicit step n (positions xⁿ, velocities v^{n−½}, constitutive
//! state of step n − 1) is, in the order of the central-difference scheme used by
//! explicit FE codes:
//!
//! 1. neighbour search at xⁿ: symmetry ghosts, counting sort into cells, neighbour list;
//! 2. deformation pass with v^{n−½} on the mid-step configuration x^{n−½} = xⁿ −
//!    ½Δt^{n−½} v^{n−½}: dρ/dt, L, de/dt; density, energy, smoothing length
//!    and the Jaumann stress update advance over Δt^{n−½}; EOS and spall give pⁿ, cⁿ;
//! 3. force pass with σⁿ: aⁿ (steps 1–3 are [`Solver::prepare`]);
//! 4. Δt^{n+½} from the CFL and force limits ([`Solver::stable_dt`]);
//! 5. kick and drift: v^{n+½} = v^{n−½} + ½(Δt^{n−½} + Δt^{n+½}) aⁿ,
//!    x^{n+1} = xⁿ + Δt^{n+½} v^{n+½} ([`Solver::advance`]).
//!
//! The strain rate is thus taken from the half-step velocity, which makes the stress
//! update second order and the scheme stable up to the usual Courant limit.
//!
//! A coupled run adds prescribed particles and external forces to step 5 and keeps
//! checkpoints of the state (the `coupling` module).

mod coupling;
mod work;

use std::time::Instant;

use hvi_case::{
    Aabb, Continuity, GradientNormalisation, KernelKind, LoadedCase, Side, SphSettings,
    SymmetryPlane,
};
use hvi_materials::{Material, StressPoint, Sym3, tensor};
use rayon::prelude::*;

use crate::SphError;
use crate::forces::{
    DeformationRates, ForceRates, PairConstants, accelerations, deformation_rates,
};
use crate::guards::{self, Guards};
use crate::kernel::{CubicSpline, Kernel, lattice_gradient_moment};
use crate::neighbours::{
    Entries, NeighbourData, NeighbourGrid, NeighbourList, add_symmetry_ghosts,
};
use crate::particles::{Particles, build_particles};
use crate::state::{Energies, Removed, Snapshot, StageTimes, StepInfo};
use coupling::CouplingLoads;
pub use coupling::{Adopted, SolverState};

/// An SPH model and its explicit integrator.
#[derive(Debug)]
pub struct Solver {
    /// The particles, one array per field.
    pub particles: Particles,
    /// The materials, indexed by [`Particles::material`].
    pub materials: Vec<Material>,
    /// Material names (the case's `[materials]` keys), indexed as `materials`.
    pub material_names: Vec<String>,
    /// Part names (the case's `[[parts]]`), indexed by [`Particles::part`].
    pub part_names: Vec<String>,
    settings: SphSettings,
    symmetry: Vec<SymmetryPlane>,
    deactivation: Option<Aabb>,
    pool: rayon::ThreadPool,
    threads: usize,
    entries: Entries,
    grid: NeighbourGrid,
    list: NeighbourList,
    /// Grid cells near disturbed material (see [`NeighbourGrid::awake_cells`]).
    awake_cells: Vec<bool>,
    /// Particle-steps whose pair sums were skipped as quiet.
    quiet_particle_steps: u64,
    deformation: Vec<DeformationRates>,
    forces: Vec<ForceRates>,
    kinetic_scratch: Vec<f64>,
    /// Under the compatible energy equation, the energy the equation of state takes at
    /// the end of the constitutive update: e^{n+1} (J/kg).
    eos_energy: Vec<f64>,
    work: work::WorkBooking,
    constants: PairConstants,
    time: f64,
    step: u64,
    dt_prev: f64,
    removed: Removed,
    /// Prescribed particles and external forces of a coupled run.
    coupling: CouplingLoads,
    prepared: bool,
    times: StageTimes,
    /// Stability guards checked every step.
    guards: Guards,
    /// Id of the next particle [`adopt`](Self::adopt)ed (above every id so far).
    next_id: u32,
    /// Particles (array indices `0..grid_particles`) that the last neighbour grid sorted;
    /// adopted ones come after them.
    grid_particles: usize,
}

fn add3(a: [f64; 3], s: f64, b: [f64; 3]) -> [f64; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// Monaghan artificial stress R/ρ² = −ε Σ_{σₐ>0} σₐ eₐ⊗eₐ / ρ² from the principal stresses
/// (the tensile part σ⁺ of [`tensor::tension_part`]).
fn artificial_stress(sigma: &Sym3, density: f64, epsilon: f64) -> Sym3 {
    // Gershgorin bound on the largest principal stress: no tension, no term.
    let bound = (0..3)
        .map(|a| {
            let off = match a {
                0 => sigma[3].abs() + sigma[5].abs(),
                1 => sigma[3].abs() + sigma[4].abs(),
                _ => sigma[4].abs() + sigma[5].abs(),
            };
            sigma[a] + off
        })
        .fold(f64::NEG_INFINITY, f64::max);
    if epsilon == 0.0 || bound <= 0.0 {
        return [0.0; 6];
    }
    let scale = -epsilon / (density * density);
    tensor::tension_part(sigma).map(|c| scale * c)
}

/// de/dt over a step: the stress work (σ/ρ²) : G with the mid-step stress
/// σ^{n−½} = ½(σ^{n−1} + σⁿ) and density, plus the artificial dissipation. The new
/// pressure depends on the new energy; one predictor with the old pressure resolves that
/// to second order. The predicted pressure carries the tension the point can carry
/// ([`Material::limit_tension`]), as the pressure of the force pass will.
#[allow(clippy::too_many_arguments)]
fn stress_work_rate(
    material: &Material,
    point: &StressPoint,
    deviatoric_old: &Sym3,
    pressure_old: f64,
    density_old: f64,
    density: f64,
    energy_old: f64,
    dt: f64,
    rates: &DeformationRates,
) -> f64 {
    let g = &rates.mass_weighted_gradient;
    let rho_mid = 0.5 * (density_old + density);
    let inv_rho2 = 1.0 / (rho_mid * rho_mid);
    let sym_g: Sym3 = [
        g[0][0],
        g[1][1],
        g[2][2],
        0.5 * (g[0][1] + g[1][0]),
        0.5 * (g[1][2] + g[2][1]),
        0.5 * (g[2][0] + g[0][2]),
    ];
    let s_mid: Sym3 = std::array::from_fn(|c| 0.5 * (deviatoric_old[c] + point.deviatoric[c]));
    let deviatoric_work = tensor::double_dot(&s_mid, &sym_g) * inv_rho2;
    let dilatation = (g[0][0] + g[1][1] + g[2][2]) * inv_rho2;
    let predicted =
        energy_old + dt * (deviatoric_work - pressure_old * dilatation + rates.dissipation_rate);
    let pressure_new = material.limit_tension(
        material
            .eos
            .evaluate(material.density, density, predicted)
            .pressure,
        point,
    );
    deviatoric_work - 0.5 * (pressure_old + pressure_new) * dilatation + rates.dissipation_rate
}

/// What particle `i` shows its neighbours: its half-step velocity and current stress.
fn neighbour_data(p: &Particles, i: usize) -> NeighbourData {
    let rho = p.density[i];
    let sigma = tensor::cauchy(&p.stress[i].deviatoric, p.pressure[i]);
    let inv_rho2 = 1.0 / (rho * rho);
    let artificial_stress = p.artificial_stress[i];
    NeighbourData {
        velocity: p.velocity[i],
        mass: p.mass[i],
        density: rho,
        sound_speed: p.sound_speed[i],
        stress_term: sigma.map(|s| s * inv_rho2),
        artificial_stress,
        part: p.part[i],
        tension: artificial_stress.iter().any(|&r| r != 0.0),
    }
}

impl Solver {
    /// Builds the particles of `case` and a solver running on `threads` threads.
    pub fn new(case: &LoadedCase, threads: usize) -> Result<Self, SphError> {
        let material_names: Vec<String> = case.materials.keys().cloned().collect();
        let materials: Vec<Material> = case.materials.values().cloned().collect();
        let particles = build_particles(&case.case, &material_names, &materials)?;
        let part_names = case.case.parts.iter().map(|p| p.name.clone()).collect();
        let mut solver = Self::from_particles(
            particles,
            materials,
            material_names,
            part_names,
            case.case.sph.clone(),
            case.case.symmetry.clone(),
            case.case.deactivation_box.clone(),
            threads,
        )?;
        solver.guards = Guards::new(case.case.guards.clone())
            .with_model_speed(hvi_case::guards::largest_initial_speed(&case.case));
        Ok(solver)
    }

    /// A solver over given particles (tests, benchmarks, particles made elsewhere), with
    /// the default guard limits.
    #[allow(clippy::too_many_arguments)]
    pub fn from_particles(
        particles: Particles,
        materials: Vec<Material>,
        material_names: Vec<String>,
        part_names: Vec<String>,
        settings: SphSettings,
        symmetry: Vec<SymmetryPlane>,
        deactivation: Option<Aabb>,
        threads: usize,
    ) -> Result<Self, SphError> {
        let threads = threads.max(1);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| SphError::Setup(format!("thread pool: {e}")))?;
        let reference_shape = match settings.kernel {
            KernelKind::CubicSpline => CubicSpline::shape(1.0 / settings.h_factor),
        };
        let constants = PairConstants {
            viscosity_alpha: settings.viscosity_alpha,
            viscosity_beta: settings.viscosity_beta,
            artificial_stress_exponent: settings.artificial_stress_exponent,
            artificial_stress_on: settings.artificial_stress_epsilon > 0.0,
            reference_shape,
            relative_position_shift: 0.0,
            volume_at_denser_density: settings.continuity == Continuity::DenserVolume,
            gradient_scale: match (settings.gradient_normalisation, settings.kernel) {
                (GradientNormalisation::Lattice, KernelKind::CubicSpline) => {
                    1.0 / lattice_gradient_moment::<CubicSpline>(settings.h_factor)
                }
                (GradientNormalisation::None, _) => 1.0,
            },
        };
        let mut solver = Self {
            particles,
            materials,
            material_names,
            part_names,
            settings,
            symmetry,
            deactivation,
            pool,
            threads,
            entries: Entries::default(),
            grid: NeighbourGrid::default(),
            list: NeighbourList::default(),
            awake_cells: Vec::new(),
            quiet_particle_steps: 0,
            deformation: Vec::new(),
            forces: Vec::new(),
            kinetic_scratch: Vec::new(),
            eos_energy: Vec::new(),
            work: work::WorkBooking::default(),
            constants,
            time: 0.0,
            step: 0,
            dt_prev: 0.0,
            removed: Removed::default(),
            coupling: CouplingLoads::default(),
            prepared: false,
            times: StageTimes::default(),
            guards: Guards::default(),
            next_id: 0,
            grid_particles: 0,
        };
        solver.next_id = solver
            .particles
            .id
            .iter()
            .map(|&i| i + 1)
            .max()
            .unwrap_or(0);
        solver.deactivate_outside_box();
        Ok(solver)
    }

    /// Simulation time tⁿ (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken since t = 0 (a restored [`SolverState`] keeps its count).
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Worker threads of the solver's pool.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The SPH settings the solver runs with (the case's `[sph]`).
    pub fn settings(&self) -> &SphSettings {
        &self.settings
    }

    /// The symmetry planes (mirrored ghosts are made across them).
    pub fn symmetry(&self) -> &[SymmetryPlane] {
        &self.symmetry
    }

    /// Replaces the stability guards' limits (see [`crate::guards`]).
    pub fn set_guard_settings(&mut self, settings: hvi_case::guards::GuardSettings) {
        self.guards = Guards::new(settings);
    }

    /// What the guards read: the particles at the current step and time.
    fn guard_state(&self) -> guards::State<'_> {
        guards::State {
            particles: &self.particles,
            materials: &self.materials,
            part_names: &self.part_names,
            forces: &self.forces,
            step: self.step,
            time: self.time,
        }
    }

    /// Accumulated wall time per stage.
    pub fn stage_times(&self) -> &StageTimes {
        &self.times
    }

    /// Particle-steps whose neighbour search and pair sums were skipped as quiet
    /// (`sph.skip_quiet`).
    pub fn quiet_particle_steps(&self) -> u64 {
        self.quiet_particle_steps
    }

    /// [`quiet_particle_steps`](Self::quiet_particle_steps) over all particle-steps run.
    pub fn quiet_share(&self) -> f64 {
        let total = self.particles.len() as f64 * self.step as f64;
        if total > 0.0 {
            self.quiet_particle_steps as f64 / total
        } else {
            0.0
        }
    }

    /// Mass, momentum and energy carried away by deactivated particles so far.
    pub fn removed(&self) -> &Removed {
        &self.removed
    }

    /// Particles still active (prescribed ones included).
    pub fn active_count(&self) -> usize {
        self.particles.active.iter().filter(|&&a| a).count()
    }

    fn support_radius(&self) -> f64 {
        let h_max = self
            .particles
            .smoothing_length
            .iter()
            .zip(&self.particles.active)
            .filter(|(_, a)| **a)
            .map(|(h, _)| *h)
            .fold(0.0, f64::max);
        CubicSpline::SUPPORT * h_max
    }

    /// Neighbour search, deformation pass, constitutive update and force pass of step n.
    pub fn prepare(&mut self) {
        let clock = Instant::now();
        if self.step > 0
            && self.settings.reorder_interval > 0
            && self
                .step
                .is_multiple_of(self.settings.reorder_interval as u64)
        {
            self.reorder_by_cell();
        }
        self.pack_entries();
        let support = self.support_radius();
        add_symmetry_ghosts(&mut self.entries, &self.symmetry, support);
        // Half-support cells: the ball searched around a particle of small h then
        // covers far fewer candidates than a 27-cell stencil of full-support cells.
        let (grid, entries) = (&mut self.grid, &self.entries);
        self.pool.install(|| grid.build(entries, 0.5 * support));
        let n = self.particles.len();
        self.grid_particles = n;
        let h_max = support / CubicSpline::SUPPORT;
        // A disturbance reaches a quiet particle in one step through at most two pair
        // passes: a moving neighbour changes a neighbour's stress in the constitutive
        // update, whose force then acts on it; two supports cover both.
        let awake = if self.settings.skip_quiet {
            let s = &self.settings;
            let (velocity, stress) = (s.quiet_velocity, s.quiet_stress);
            let (grid, awake) = (&self.grid, &mut self.awake_cells);
            self.pool
                .install(|| grid.awake_cells(2.0 * support, velocity, stress, awake));
            Some(self.awake_cells.as_slice())
        } else {
            None
        };
        let (grid, entries, list) = (&self.grid, &self.entries, &mut self.list);
        self.pool
            .install(|| list.build(grid, entries, CubicSpline::SUPPORT, h_max, awake));
        self.times.particle_steps += entries.included[..n].iter().filter(|&&i| i).count() as u64;
        if let Some(awake) = awake {
            self.quiet_particle_steps += (0..n)
                .filter(|&i| entries.included[i] && !awake[grid.entry_cell[i] as usize])
                .count() as u64;
        }
        self.times.neighbour_search += clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let dt = self.dt_prev;
        self.deformation.resize(n, DeformationRates::default());
        if dt > 0.0 {
            let mid_step = PairConstants {
                relative_position_shift: -0.5 * dt,
                ..self.constants
            };
            let (grid, list, entries, constants, out) = (
                &self.grid,
                &self.list,
                &self.entries,
                &mid_step,
                &mut self.deformation,
            );
            self.pool.install(|| match self.settings.kernel {
                KernelKind::CubicSpline => {
                    deformation_rates::<CubicSpline>(grid, list, entries, constants, out)
                }
            });
        }
        let deformation_time = clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        self.update_constitutive_state(dt);
        self.entries.refresh_ghosts();
        let (grid, entries) = (&mut self.grid, &self.entries);
        self.pool.install(|| grid.gather_data(entries));
        self.times.stress_update += clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        self.forces.resize(n, ForceRates::default());
        let (grid, list, entries, constants, out) = (
            &self.grid,
            &self.list,
            &self.entries,
            &self.constants,
            &mut self.forces,
        );
        self.pool.install(|| match self.settings.kernel {
            KernelKind::CubicSpline => {
                accelerations::<CubicSpline>(grid, list, entries, constants, out)
            }
        });
        if dt > 0.0 && self.constants.artificial_stress_on && !self.compatible_energy() {
            let p = &mut self.particles;
            for ((e, rates), active) in p
                .internal_energy
                .iter_mut()
                .zip(&self.forces)
                .zip(&p.active)
            {
                if *active {
                    *e += dt * rates.artificial_stress_heating;
                }
            }
        }
        self.times.forces += deformation_time + clock.elapsed().as_secs_f64();
        self.prepared = true;
    }

    /// Entries for the neighbour search: positions, smoothing lengths, half-step
    /// velocities and the stress of the last constitutive update.
    fn pack_entries(&mut self) {
        let n = self.particles.len();
        self.entries.clear();
        self.entries.position.resize(n, [0.0; 4]);
        self.entries.data.resize(n, NeighbourData::default());
        self.entries
            .included
            .extend_from_slice(&self.particles.active);
        self.entries.n_real = n;
        let p = &self.particles;
        let entries = &mut self.entries;
        self.pool.install(|| {
            entries
                .data
                .par_iter_mut()
                .zip(entries.position.par_iter_mut())
                .enumerate()
                .with_min_len(1024)
                .for_each(|(i, (data, pos))| {
                    if p.active[i] {
                        let x = p.position[i];
                        *pos = [x[0], x[1], x[2], p.smoothing_length[i]];
                        *data = neighbour_data(p, i);
                    }
                });
        });
    }

    /// Density, energy and smoothing length over `dt` from the deformation rates, the
    /// deviatoric stress update, EOS and spall; refreshes the real entries' data. Under
    /// the compatible energy equation e stays as the kick booked it, and the EOS takes
    /// e^{n+1} predicted half a step on.
    fn update_constitutive_state(&mut self, dt: f64) {
        let h_min = self.settings.h_min_factor;
        let h_max = self.settings.h_max_factor;
        let epsilon = self.settings.artificial_stress_epsilon;
        let continuity = self.settings.continuity;
        let compatible = self.compatible_energy();
        let materials = &self.materials;
        let rates = &self.deformation;
        let p = &mut self.particles;
        let entries = &mut self.entries;
        // Only the compatible equation's EOS takes another energy than e.
        let eos_energy = &mut self.eos_energy;
        if compatible {
            eos_energy.clear();
            eos_energy.extend_from_slice(&p.internal_energy);
        } else {
            eos_energy.resize(p.len(), 0.0);
        }
        self.pool.install(|| {
            if dt > 0.0 {
                let (active, h0, material, pressure) = (
                    &p.active,
                    &p.initial_smoothing_length,
                    &p.material,
                    &p.pressure,
                );
                p.density
                    .par_iter_mut()
                    .zip(p.internal_energy.par_iter_mut())
                    .zip(p.smoothing_length.par_iter_mut())
                    .zip(p.stress.par_iter_mut())
                    .zip(eos_energy.par_iter_mut())
                    .enumerate()
                    .with_min_len(512)
                    .for_each(|(i, ((((rho, e), h), point), eos_e))| {
                        if !active[i] {
                            return;
                        }
                        let r = &rates[i];
                        let m = &materials[material[i] as usize];
                        let rho_old = *rho;
                        match continuity {
                            Continuity::Mass => {
                                *h *= 1.0 - dt * r.density_rate / (3.0 * *rho);
                                *rho += dt * r.density_rate;
                            }
                            Continuity::Volume | Continuity::DenserVolume => {
                                let l = &r.velocity_gradient;
                                let divergence = l[0][0] + l[1][1] + l[2][2];
                                *h *= (dt * divergence / 3.0).exp();
                                *rho *= (-dt * divergence).exp();
                            }
                        }
                        *h = h.clamp(h_min * h0[i], h_max * h0[i]);
                        let deviatoric_old = point.deviatoric;
                        m.update_deviatoric(point, &r.velocity_gradient, dt, *rho, *e, pressure[i]);
                        // The compatible equation books the work after the kick; its e is
                        // at the half step n + 1/2, half a step short of the EOS's n + 1.
                        let span = if compatible { 0.5 * dt } else { dt };
                        let rate = stress_work_rate(
                            m,
                            point,
                            &deviatoric_old,
                            pressure[i],
                            rho_old,
                            *rho,
                            *e,
                            span,
                            r,
                        );
                        if compatible {
                            *eos_e = *e + span * rate;
                        } else {
                            *e += span * rate;
                        }
                    });
            }
            let energy = if compatible {
                &*eos_energy
            } else {
                &p.internal_energy
            };
            let (active, density, material) = (&p.active, &p.density, &p.material);
            p.stress
                .par_iter_mut()
                .zip(p.pressure.par_iter_mut())
                .zip(p.sound_speed.par_iter_mut())
                .zip(p.artificial_stress.par_iter_mut())
                .enumerate()
                .with_min_len(512)
                .for_each(|(i, (((point, pressure), c), r))| {
                    if !active[i] {
                        return;
                    }
                    let m = &materials[material[i] as usize];
                    let eos = m.pressure(density[i], energy[i], point);
                    *pressure = eos.pressure;
                    *c = m.longitudinal_wave_speed(eos.sound_speed, density[i]);
                    *r = artificial_stress(
                        &tensor::cauchy(&point.deviatoric, eos.pressure),
                        density[i],
                        epsilon,
                    );
                });
            let p = &*p;
            entries.data[..p.len()]
                .par_iter_mut()
                .enumerate()
                .with_min_len(1024)
                .for_each(|(i, data)| {
                    if p.active[i] {
                        *data = neighbour_data(p, i);
                    }
                });
        });
    }

    /// Stable step of particle `i` (s): the CFL limit with the viscous term of Monaghan
    /// (1992), cfl · h/(c + 1.2(α c + β μmax)), and the force limit 0.25 √(h/|a|).
    fn particle_dt(&self, i: usize) -> f64 {
        let s = &self.settings;
        let p = &self.particles;
        let rates = &self.forces[i];
        let h = p.smoothing_length[i];
        let c = p.sound_speed[i];
        let dt_cfl =
            s.cfl * h / (c + 1.2 * (s.viscosity_alpha * c + s.viscosity_beta * rates.mu_max));
        let a = rates.acceleration;
        let a_norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let dt_force = if a_norm > 0.0 {
            0.25 * (h / a_norm).sqrt()
        } else {
            f64::INFINITY
        };
        dt_cfl.min(dt_force)
    }

    /// Largest stable step from the prepared rates: the smallest
    /// particle step (`particle_dt`), growth limited to 10 % per step.
    pub fn stable_dt(&self) -> f64 {
        let p = &self.particles;
        let dt = self.pool.install(|| {
            (0..p.len())
                .into_par_iter()
                .with_min_len(1024)
                .filter(|&i| p.active[i])
                .map(|i| self.particle_dt(i))
                .reduce(|| f64::INFINITY, f64::min)
        });
        if self.dt_prev > 0.0 {
            dt.min(1.1 * self.dt_prev)
        } else {
            dt
        }
    }

    /// [`stable_dt`](Self::stable_dt), checked against the time-step floor of the guards
    /// (`guards.dt_floor` times the first stable step); a violation names the particle
    /// with the smallest step, at the current (prepared) step and time.
    pub fn guarded_stable_dt(&mut self) -> Result<f64, SphError> {
        let dt = self.stable_dt();
        let mut guards = std::mem::take(&mut self.guards);
        let checked = guards.check_dt(dt, &self.guard_state(), || {
            let p = &self.particles;
            (0..p.len())
                .filter(|&i| p.active[i])
                .min_by(|&a, &b| self.particle_dt(a).total_cmp(&self.particle_dt(b)))
                .unwrap_or(0)
        });
        self.guards = guards;
        checked.map_err(|v| SphError::Guard(Box::new(v)))?;
        Ok(dt)
    }

    /// Kick and drift from step n to n + 1 with the prepared accelerations, plus the
    /// external forces (cleared afterwards); prescribed particles take their prescribed
    /// velocity instead of the kick.
    pub fn advance(&mut self, dt: f64) -> Result<StepInfo, SphError> {
        if !self.prepared {
            self.prepare();
        }
        self.prepared = false;
        let clock = Instant::now();
        let n = self.particles.len();
        let dt_kick = 0.5 * (self.dt_prev + dt);
        let loaded = self.coupling.has_loads();
        let compatible = self.compatible_energy();
        if compatible {
            self.keep_previous_velocity();
        }
        let (forces, coupling) = (&self.forces, &self.coupling);
        self.kinetic_scratch.resize(n, 0.0);
        let p = &mut self.particles;
        let (mass, active) = (&p.mass, &p.active);
        let kinetic_scratch = &mut self.kinetic_scratch;
        self.pool.install(|| {
            p.velocity
                .par_iter_mut()
                .zip(p.position.par_iter_mut())
                .zip(p.acceleration.par_iter_mut())
                .zip(kinetic_scratch.par_iter_mut())
                .enumerate()
                .with_min_len(1024)
                .for_each(|(i, (((v, x), a), ke))| {
                    if !active[i] {
                        *ke = 0.0;
                        return;
                    }
                    *a = coupling.acceleration(i, forces[i].acceleration, mass[i]);
                    if let Some(u) = coupling.prescribed_velocity(i) {
                        *v = u;
                        *x = add3(*x, dt, u);
                        *ke = 0.0;
                        return;
                    }
                    let v_old = *v;
                    *v = add3(*v, dt_kick, *a);
                    *x = add3(*x, dt, *v);
                    // The compatible equation's balance pairs e^{n+½} with v^{n+½}.
                    let vm = if compatible {
                        *v
                    } else {
                        std::array::from_fn(|k| 0.5 * (v_old[k] + v[k]))
                    };
                    *ke = 0.5 * mass[i] * (vm[0] * vm[0] + vm[1] * vm[1] + vm[2] * vm[2]);
                });
        });
        let kinetic: f64 = self.kinetic_scratch.iter().sum();
        if compatible {
            let work_clock = Instant::now();
            self.book_kick_work(dt_kick);
            let work_s = work_clock.elapsed().as_secs_f64();
            self.times.forces += work_s;
            self.times.integration -= work_s;
        }
        // eⁿ, which the kick left alone, or e^{n+½} as the compatible equation booked it:
        // either way at the kinetic energy's time.
        let p = &self.particles;
        let internal: f64 = p
            .mass
            .iter()
            .zip(&p.internal_energy)
            .zip(&p.active)
            .filter(|(_, a)| **a)
            .map(|((m, e), _)| m * e)
            .sum();
        let energies = Energies {
            time: self.time,
            kinetic,
            internal,
            removed: self.removed.kinetic + self.removed.internal,
            momentum: self.momentum(),
            mass: self
                .particles
                .mass
                .iter()
                .zip(&self.particles.active)
                .enumerate()
                .filter(|(i, (_, a))| **a && !self.coupling.is_prescribed(*i))
                .map(|(_, (m, _))| m)
                .sum::<f64>()
                + self.removed.mass,
            active: self.active_count(),
        };
        self.apply_symmetry_planes();
        self.deactivate_outside_box();
        self.coupling.clear_forces();
        let max_neighbours = self.forces.iter().map(|r| r.neighbours).max().unwrap_or(0);
        self.time += dt;
        self.step += 1;
        self.dt_prev = dt;
        let mut guards = std::mem::take(&mut self.guards);
        let checked = guards.check_state(&self.guard_state(), &energies, loaded);
        self.guards = guards;
        checked.map_err(|v| SphError::Guard(Box::new(v)))?;
        self.times.integration += clock.elapsed().as_secs_f64();
        Ok(StepInfo {
            dt,
            energies,
            max_neighbours,
        })
    }

    /// One whole step with the stable dt, capped at `dt_cap`.
    pub fn step(&mut self, dt_cap: f64) -> Result<StepInfo, SphError> {
        self.prepare();
        self.advance_stable(dt_cap)
    }

    /// [`advance`](Self::advance) with the stable dt capped at `dt_cap` (after
    /// [`prepare`](Self::prepare), which it calls if needed).
    pub fn advance_stable(&mut self, dt_cap: f64) -> Result<StepInfo, SphError> {
        if !self.prepared {
            self.prepare();
        }
        let dt = self.guarded_stable_dt()?.min(dt_cap);
        self.advance_checked(dt)
    }

    /// [`advance`](Self::advance) with [`hvi_case::step_towards`] the stable dt and the
    /// `remaining` time (s) to the next output or end time: that interval ends in even
    /// steps rather than one truncated step.
    pub fn advance_towards(&mut self, remaining: f64) -> Result<StepInfo, SphError> {
        if !self.prepared {
            self.prepare();
        }
        let dt = hvi_case::step_towards(self.guarded_stable_dt()?, remaining);
        self.advance_checked(dt)
    }

    fn advance_checked(&mut self, dt: f64) -> Result<StepInfo, SphError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SphError::Setup(format!(
                "no stable time step at step {} (dt = {dt:e})",
                self.step
            )));
        }
        self.advance(dt)
    }

    /// Momentum of active plus removed material (kg m/s), at the half step velocities;
    /// prescribed particles are left out (their motion is whatever prescribes it).
    pub fn momentum(&self) -> [f64; 3] {
        let p = &self.particles;
        let mut m = self.removed.momentum;
        for i in 0..p.len() {
            if p.active[i] && !self.coupling.is_prescribed(i) {
                for k in 0..3 {
                    m[k] += p.mass[i] * p.velocity[i][k];
                }
            }
        }
        m
    }

    /// Reflects particles that crossed a symmetry plane back onto the material side
    /// (prescribed particles follow their prescription).
    fn apply_symmetry_planes(&mut self) {
        let p = &mut self.particles;
        for plane in &self.symmetry {
            let k = plane.axis.index();
            for i in 0..p.len() {
                let crossed = match plane.keep {
                    Side::Above => p.position[i][k] < plane.position,
                    Side::Below => p.position[i][k] > plane.position,
                };
                if crossed && p.active[i] && !self.coupling.is_prescribed(i) {
                    p.position[i][k] = 2.0 * plane.position - p.position[i][k];
                    p.velocity[i][k] = -p.velocity[i][k];
                }
            }
        }
    }

    /// Deactivates the particles outside the deactivation box, except prescribed ones
    /// (whatever prescribes them carries their mass).
    fn deactivate_outside_box(&mut self) {
        let Some(b) = &self.deactivation else { return };
        let p = &mut self.particles;
        for i in 0..p.len() {
            if !p.active[i] || self.coupling.is_prescribed(i) {
                continue;
            }
            let x = p.position[i];
            if (0..3).any(|k| x[k] < b.min[k] || x[k] > b.max[k]) {
                p.active[i] = false;
                let v = p.velocity[i];
                let m = p.mass[i];
                self.removed.count += 1;
                self.removed.mass += m;
                for k in 0..3 {
                    self.removed.momentum[k] += m * v[k];
                }
                self.removed.kinetic += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                self.removed.internal += m * p.internal_energy[i];
            }
        }
    }

    /// Permutes the particle arrays into the cell order of the last grid, dropping
    /// deactivated particles.
    fn reorder_by_cell(&mut self) {
        let n = self.particles.len() as u32;
        let sorted = self.grid_particles as u32;
        // Particles adopted since the grid was built keep their places at the end.
        let order: Vec<u32> = self
            .grid
            .cell_order()
            .iter()
            .copied()
            .filter(|&e| e < sorted)
            .chain(sorted..n)
            .collect();
        if order.len() <= n as usize {
            self.particles.permute(&order);
            self.coupling.permute(&order);
        }
    }

    /// Copy of the active particles' fields.
    pub fn snapshot(&self) -> Snapshot {
        let p = &self.particles;
        let mut s = Snapshot {
            time: self.time,
            ..Default::default()
        };
        for i in (0..p.len()).filter(|&i| p.active[i]) {
            s.id.push(p.id[i]);
            s.part.push(p.part[i]);
            s.position.push(p.position[i]);
            s.velocity.push(p.velocity[i]);
            s.mass.push(p.mass[i]);
            s.density.push(p.density[i]);
            s.smoothing_length.push(p.smoothing_length[i]);
            s.pressure.push(p.pressure[i]);
            s.von_mises.push(tensor::von_mises(&p.stress[i].deviatoric));
            s.plastic_strain.push(p.stress[i].plastic_strain);
            s.internal_energy.push(p.internal_energy[i]);
            s.temperature.push(p.stress[i].temperature);
            s.damage.push(p.stress[i].damage);
            s.failed.push(p.stress[i].failed);
        }
        s
    }
}
