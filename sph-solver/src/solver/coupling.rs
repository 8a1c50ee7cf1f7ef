//! Coupling hooks of the solver: prescribed particles, external forces, and an
//! in-memory copy of the state for checkpoints.
//!
//! In a coupled run (see [`crate::participant`]) some particles are tied to a structure
//! (slaves: their half-step velocity is the structure's, interpolated by the coupler)
//! and others are pushed by contact forces. Both are held here in arrays parallel to the
//! particle arrays and permuted with them when the solver reorders particles by cell, so
//! they stay with the same particle ids. An uncoupled solver keeps them empty, and its
//! step is then exactly the uncoupled one.

use super::{Solver, add3};
use crate::neighbours::NeighbourGrid;
use crate::particles::Particles;
use crate::state::Removed;

/// Prescribed velocities and external forces, indexed like the particle arrays.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(super) struct CouplingLoads {
    /// Whether particle i's velocity is prescribed; empty while none is.
    prescribed: Vec<bool>,
    /// The prescribed half-step velocity v^{n+½} of particle i (m/s).
    velocity: Vec<[f64; 3]>,
    /// External force on particle i for the coming step (N); empty while none is set.
    force: Vec<[f64; 3]>,
}

impl CouplingLoads {
    pub(super) fn is_prescribed(&self, i: usize) -> bool {
        self.prescribed.get(i).copied().unwrap_or(false)
    }

    /// v^{n+½} of particle i when it is prescribed.
    pub(super) fn prescribed_velocity(&self, i: usize) -> Option<[f64; 3]> {
        self.is_prescribed(i).then(|| self.velocity[i])
    }

    /// Acceleration of particle i of mass `mass` (kg) in the kick: the SPH acceleration
    /// `sph` (m/s²) plus f_ext/m.
    pub(super) fn acceleration(&self, i: usize, sph: [f64; 3], mass: f64) -> [f64; 3] {
        match self.force.get(i) {
            Some(f) => add3(sph, 1.0 / mass, *f),
            None => sph,
        }
    }

    /// Whether any particle is prescribed or has an external force this step.
    pub(super) fn has_loads(&self) -> bool {
        self.prescribed.iter().any(|&p| p) || !self.force.is_empty()
    }

    /// Forces act for one step only.
    pub(super) fn clear_forces(&mut self) {
        self.force.clear();
    }

    /// Extends the arrays in use to `n` particles (appended ones are free).
    pub(super) fn grow(&mut self, n: usize) {
        if !self.prescribed.is_empty() {
            self.prescribed.resize(n, false);
            self.velocity.resize(n, [0.0; 3]);
        }
        if !self.force.is_empty() {
            self.force.resize(n, [0.0; 3]);
        }
    }

    /// Applies the particle arrays' permutation `order` (see [`Particles::permute`]).
    pub(super) fn permute(&mut self, order: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            if !v.is_empty() {
                *v = order.iter().map(|&k| v[k as usize]).collect();
            }
        }
        apply(&mut self.prescribed, order);
        apply(&mut self.velocity, order);
        apply(&mut self.force, order);
    }
}

/// Everything a step depends on, kept in memory by [`Solver::save_state`]: the
/// particles with their coupling loads, time, step count and previous step, the removed
/// totals, the stability guards' references, and the last neighbour grid (its cell order is the next reordering's
/// permutation). Scratch arrays are rebuilt by every `prepare` and are left out.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SolverState {
    particles: Particles,
    coupling: CouplingLoads,
    grid: NeighbourGrid,
    time: f64,
    step: u64,
    dt_prev: f64,
    removed: Removed,
    /// The guards' first-step references (energy, step, speed bound), so a restored run
    /// checks against the same ones as the uninterrupted run.
    guards: crate::guards::Guards,
    /// Particle-steps skipped as quiet so far (a diagnostic that a restart continues).
    quiet_particle_steps: u64,
    /// Id of the next adopted particle and the particles the last grid sorted.
    next_id: u32,
    grid_particles: usize,
}

/// A particle handed over by the structure (the hybrid zone, see
/// [`hvi_protocol::NewParticle`]), at the solver's current time level: position xⁿ,
/// velocity v^{n−½}.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adopted {
    /// Part index into the case's `parts`.
    pub part: u16,
    /// Material index into [`crate::Solver::materials`].
    pub material: u16,
    /// Position xⁿ (m).
    pub position: [f64; 3],
    /// Velocity v^{n−½} (m/s).
    pub velocity: [f64; 3],
    /// Mass (kg).
    pub mass: f64,
    /// Density (kg/m³).
    pub density: f64,
    /// Smoothing length h (m).
    pub smoothing_length: f64,
    /// Specific internal energy (J/kg).
    pub internal_energy: f64,
    /// Constitutive state: deviatoric stress, plastic strain, temperature, damage, failure.
    pub stress: hvi_materials::StressPoint,
    /// Pressure (Pa).
    pub pressure: f64,
    /// Longitudinal sound speed (m/s).
    pub sound_speed: f64,
}

impl Solver {
    /// Prescribes v^{n+½} = `velocity` (m/s) for the particle at array index `index`
    /// from the next [`advance`](Self::advance) on, in place of its own kick (its
    /// position then follows x^{n+1} = xⁿ + dt v^{n+½}); it stays prescribed, at the
    /// last velocity given, for the rest of the run. Its mass and kinetic energy then
    /// belong to whatever prescribes it (the structure in a coupled run), so the
    /// balances in [`StepInfo`](crate::StepInfo) and [`momentum`](Self::momentum) leave
    /// it out; symmetry planes and the deactivation box leave it alone too.
    ///
    /// # Panics
    /// If `index` is not below the particle count.
    pub fn prescribe(&mut self, index: usize, velocity: [f64; 3]) {
        let n = self.particles.len();
        assert!(index < n, "particle index {index} of {n}");
        let c = &mut self.coupling;
        c.prescribed.resize(n, false);
        c.velocity.resize(n, [0.0; 3]);
        c.prescribed[index] = true;
        c.velocity[index] = velocity;
    }

    /// Ends the prescription of the particle at array index `index` (a tied slave whose
    /// face went away): from the next [`advance`](Self::advance) on it kicks with its own
    /// forces from its last velocity, and the balances count it again. Nothing happens
    /// to a particle that is not prescribed.
    pub fn release(&mut self, index: usize) {
        if let Some(p) = self.coupling.prescribed.get_mut(index) {
            *p = false;
        }
    }

    /// Whether the particle at array index `index` has a prescribed velocity.
    pub fn is_prescribed(&self, index: usize) -> bool {
        self.coupling.is_prescribed(index)
    }

    /// Adds `force` (N) to the external force on the particle at array index `index`
    /// for the next [`advance`](Self::advance): its acceleration in the kick becomes
    /// f_sph/m + f_ext/m. External forces are cleared after each advance.
    ///
    /// # Panics
    /// If `index` is not below the particle count.
    pub fn add_external_force(&mut self, index: usize, force: [f64; 3]) {
        let n = self.particles.len();
        assert!(index < n, "particle index {index} of {n}");
        let f = &mut self.coupling.force;
        f.resize(n, [0.0; 3]);
        f[index] = add3(f[index], 1.0, force);
    }

    /// The SPH force m·aⁿ (N) on the particle at array index `index` from the last
    /// [`prepare`](Self::prepare) (its own pair sums, without external forces); zero
    /// before the first.
    pub fn sph_force(&self, index: usize) -> [f64; 3] {
        let a = self.forces.get(index).map_or([0.0; 3], |r| r.acceleration);
        let m = self.particles.mass[index];
        [m * a[0], m * a[1], m * a[2]]
    }

    /// A copy of the state between steps (after [`advance`](Self::advance), before the
    /// next [`prepare`](Self::prepare)); [`restore_state`](Self::restore_state) then
    /// continues bitwise as if the run had never left it.
    pub fn save_state(&self) -> SolverState {
        SolverState {
            particles: self.particles.clone(),
            coupling: self.coupling.clone(),
            grid: self.grid.clone(),
            time: self.time,
            step: self.step,
            dt_prev: self.dt_prev,
            removed: self.removed,
            guards: self.guards.clone(),
            quiet_particle_steps: self.quiet_particle_steps,
            next_id: self.next_id,
            grid_particles: self.grid_particles,
        }
    }

    /// Appends `particles` between steps (after [`advance`](Self::advance), before the
    /// next [`prepare`](Self::prepare), whose neighbour search then includes them) and
    /// returns their ids, new and ascending. Their smoothing length is also their h0;
    /// acceleration and artificial stress start at zero.
    pub fn adopt(&mut self, particles: &[Adopted]) -> Vec<u32> {
        let mut ids = Vec::with_capacity(particles.len());
        for a in particles {
            let id = self.next_id;
            self.next_id += 1;
            ids.push(id);
            let p = &mut self.particles;
            p.id.push(id);
            p.part.push(a.part);
            p.material.push(a.material);
            p.position.push(a.position);
            p.velocity.push(a.velocity);
            p.acceleration.push([0.0; 3]);
            p.mass.push(a.mass);
            p.density.push(a.density);
            p.smoothing_length.push(a.smoothing_length);
            p.initial_smoothing_length.push(a.smoothing_length);
            p.internal_energy.push(a.internal_energy);
            p.stress.push(a.stress);
            p.pressure.push(a.pressure);
            p.sound_speed.push(a.sound_speed);
            p.artificial_stress.push([0.0; 6]);
            p.active.push(true);
        }
        self.coupling.grow(self.particles.len());
        ids
    }

    /// Returns to `state`; the next step starts with a fresh [`prepare`](Self::prepare).
    pub fn restore_state(&mut self, state: &SolverState) {
        self.particles = state.particles.clone();
        self.coupling = state.coupling.clone();
        self.grid = state.grid.clone();
        self.time = state.time;
        self.step = state.step;
        self.dt_prev = state.dt_prev;
        self.removed = state.removed;
        self.guards = state.guards.clone();
        self.quiet_particle_steps = state.quiet_particle_steps;
        self.next_id = state.next_id;
        self.grid_particles = state.grid_particles;
        self.prepared = false;
    }
}
