//! Stability guards of the SPH solver (limits and defaults in [`hvi_case::guards`]).
//!
//! After every kick and drift `Guards::check_state` looks, particle by particle, for a
//! position, velocity, density or internal energy that is not finite, a density below
//! `density_min` · ρ0 or above `density_max` · ρ0, a speed above `speed_factor` ·
//! (v_max + c_max) of the first step and more than `max_neighbours` neighbours, and then
//! at the total energy: kinetic + internal + removed may not grow by more than
//! `energy_growth` of its first-step value while no external force or prescribed
//! velocity acts (the solver does not know the work of coupling loads, so the energy
//! guard stays off from the first step that has any). Before each step
//! `Guards::check_dt` compares the stable step with `dt_floor` times the first one.
//!
//! The references (first stable step, first total energy, speed bound) are taken at the
//! first step the solver takes and kept for the rest of the run, restores included.

use hvi_case::guards::{Culprit, GuardKind, GuardSettings, GuardViolation};
use hvi_materials::Material;

use crate::forces::ForceRates;
use crate::particles::Particles;
use crate::state::Energies;

/// The guard limits and the first-step references they are relative to.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Guards {
    settings: GuardSettings,
    /// First stable step (s).
    dt_first: Option<f64>,
    /// `speed_factor` · (largest speed + largest sound speed) at the first check (m/s).
    speed_limit: Option<f64>,
    /// Total energy at the first check (J).
    energy_first: Option<f64>,
    /// An external force or prescribed velocity has acted: energy is not closed.
    loaded: bool,
    /// Largest initial speed of any part of the case, SPH or FE (m/s): the speed bound
    /// starts from the larger of this and the particles' own largest speed.
    model_speed: f64,
}

/// The particle state a check reads, with the step and time it belongs to.
#[derive(Clone, Copy, Debug)]
pub(crate) struct State<'a> {
    pub particles: &'a Particles,
    pub materials: &'a [Material],
    pub part_names: &'a [String],
    /// The last force pass, for its neighbour counts.
    pub forces: &'a [ForceRates],
    pub step: u64,
    /// s
    pub time: f64,
}

impl State<'_> {
    fn violation(&self, i: usize, kind: GuardKind) -> GuardViolation {
        let p = self.particles;
        GuardViolation {
            kind,
            culprit: Culprit::Particle(u64::from(p.id[i])),
            part: self
                .part_names
                .get(p.part[i] as usize)
                .cloned()
                .unwrap_or_default(),
            position: p.position[i],
            step: self.step,
            time: self.time,
        }
    }
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

impl Guards {
    /// Guards with `settings` as their limits and no first-step references yet.
    pub fn new(settings: GuardSettings) -> Self {
        Self {
            settings,
            ..Self::default()
        }
    }

    /// These limits, with the speed bound taken from at least `speed` (m/s), the largest
    /// initial speed of the whole model ([`hvi_case::guards::largest_initial_speed`]).
    pub fn with_model_speed(self, speed: f64) -> Self {
        Self {
            model_speed: speed,
            ..self
        }
    }

    /// Checks the stable step `dt` (s) of the coming step against `dt_floor` times the
    /// first one (recorded by the first call); `limiting` gives the particle with the
    /// smallest step, asked for only on a violation.
    pub(crate) fn check_dt(
        &mut self,
        dt: f64,
        state: &State<'_>,
        limiting: impl FnOnce() -> usize,
    ) -> Result<(), GuardViolation> {
        let first = *self.dt_first.get_or_insert(dt);
        let limit = self.settings.dt_floor * first;
        if dt < limit {
            return Err(state.violation(limiting(), GuardKind::TimeStep { dt, limit }));
        }
        Ok(())
    }

    /// Every per-particle guard on the state after a step, then the energy guard on the
    /// step's balances `energies`; `loaded` says whether external forces or prescribed
    /// velocities acted in the step.
    pub(crate) fn check_state(
        &mut self,
        state: &State<'_>,
        energies: &Energies,
        loaded: bool,
    ) -> Result<(), GuardViolation> {
        let p = state.particles;
        let g = &self.settings;
        let active = || (0..p.len()).filter(|&i| p.active[i]);
        let speed_limit = *self.speed_limit.get_or_insert_with(|| {
            let v = active()
                .map(|i| norm(&p.velocity[i]))
                .fold(self.model_speed, f64::max);
            let c = active().map(|i| p.sound_speed[i]).fold(0.0, f64::max);
            g.speed_factor * (v + c)
        });
        for i in active() {
            let rho0 = state.materials[p.material[i] as usize].density;
            let rho = p.density[i];
            let kind = if !p.position[i].iter().all(|x| x.is_finite()) {
                Some(GuardKind::NonFinite { what: "position" })
            } else if !p.velocity[i].iter().all(|x| x.is_finite()) {
                Some(GuardKind::NonFinite { what: "velocity" })
            } else if !rho.is_finite() {
                Some(GuardKind::NonFinite { what: "density" })
            } else if !p.internal_energy[i].is_finite() {
                Some(GuardKind::NonFinite {
                    what: "internal energy",
                })
            } else if rho <= g.density_min * rho0 || rho <= 0.0 {
                Some(GuardKind::DensityCollapse {
                    density: rho,
                    limit: g.density_min * rho0,
                })
            } else if rho > g.density_max * rho0 {
                Some(GuardKind::DensityCap {
                    density: rho,
                    limit: g.density_max * rho0,
                })
            } else if norm(&p.velocity[i]) > speed_limit {
                Some(GuardKind::Speed {
                    speed: norm(&p.velocity[i]),
                    limit: speed_limit,
                })
            } else {
                state
                    .forces
                    .get(i)
                    .map(|f| f.neighbours)
                    .filter(|&n| n > g.max_neighbours)
                    .map(|count| GuardKind::Neighbours {
                        count,
                        limit: g.max_neighbours,
                    })
            };
            if let Some(kind) = kind {
                return Err(state.violation(i, kind));
            }
        }
        self.check_energy(state, energies, loaded)
    }

    fn check_energy(
        &mut self,
        state: &State<'_>,
        energies: &Energies,
        loaded: bool,
    ) -> Result<(), GuardViolation> {
        self.loaded |= loaded;
        let total = energies.total();
        let initial = *self.energy_first.get_or_insert(total);
        let limit = self.settings.energy_growth;
        if self.loaded || initial <= 0.0 || total <= initial * (1.0 + limit) {
            return Ok(());
        }
        let p = state.particles;
        let specific = |i: usize| 0.5 * norm(&p.velocity[i]).powi(2) + p.internal_energy[i];
        let worst = (0..p.len())
            .filter(|&i| p.active[i])
            .max_by(|&a, &b| specific(a).total_cmp(&specific(b)));
        match worst {
            Some(i) => Err(state.violation(
                i,
                GuardKind::EnergyGrowth {
                    initial,
                    total,
                    limit,
                },
            )),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use hvi_case::SphSettings;
    use hvi_case::guards::{GuardKind, GuardSettings, GuardViolation};
    use hvi_materials::Material;

    use crate::particles::Particles;
    use crate::{Solver, SphError};

    /// A 6³ lattice block of Al6061-T6 at 1 mm spacing moving at `speed` along x, with
    /// the guard limits `guards`.
    fn block(speed: f64, guards: GuardSettings) -> Solver {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/materials.toml");
        let lib: BTreeMap<String, Material> =
            toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let m = lib["Al6061-T6"].clone();
        let dx = 1e-3;
        let mut p = Particles::default();
        for i in 0..6 {
            for j in 0..6 {
                for k in 0..6 {
                    let x = [i, j, k].map(|c| (c as f64 + 0.5) * dx);
                    p.push(
                        0,
                        0,
                        &m,
                        x,
                        [speed, 0.0, 0.0],
                        m.density * dx.powi(3),
                        1.2 * dx,
                    );
                }
            }
        }
        let mut s = Solver::from_particles(
            p,
            vec![m],
            vec!["Al6061-T6".into()],
            vec!["block".into()],
            SphSettings::default(),
            Vec::new(),
            None,
            1,
        )
        .unwrap();
        s.set_guard_settings(guards);
        s
    }

    fn violation(r: Result<crate::StepInfo, SphError>) -> GuardViolation {
        match r {
            Err(SphError::Guard(v)) => *v,
            other => panic!("expected a guard violation, got {other:?}"),
        }
    }

    /// Index of the particle with id `id`.
    fn index(s: &Solver, id: u32) -> usize {
        s.particles.id.iter().position(|&x| x == id).unwrap()
    }

    #[test]
    fn regular_steps_pass_every_guard() {
        let mut s = block(100.0, GuardSettings::default());
        for _ in 0..20 {
            s.step(f64::INFINITY).unwrap();
        }
    }

    /// Particle 0 comes first in the arrays, so what it does to its neighbours in the
    /// same step is found after it.
    #[test]
    fn nan_velocity_names_the_particle() {
        let mut s = block(100.0, GuardSettings::default());
        s.step(f64::INFINITY).unwrap();
        s.particles.velocity[0][1] = f64::NAN;
        let v = violation(s.step(f64::INFINITY));
        assert!(matches!(v.kind, GuardKind::NonFinite { .. }), "{v}");
        assert_eq!(v.culprit, hvi_case::guards::Culprit::Particle(0));
        assert_eq!(v.part, "block");
        assert_eq!(v.step, 2);
        assert_eq!(v.time, s.time());
        assert_eq!(v.step, s.step_count());
    }

    #[test]
    fn collapsed_and_overcompressed_density() {
        let mut s = block(0.0, GuardSettings::default());
        s.particles.density[0] = 1.0;
        let v = violation(s.step(f64::INFINITY));
        assert!(
            matches!(v.kind, GuardKind::DensityCollapse { density, limit }
                if density == 1.0 && limit == 1e-3 * s.materials[0].density),
            "{v}"
        );
        assert_eq!(v.position, s.particles.position[0]);
        let mut s = block(0.0, GuardSettings::default());
        s.particles.density[0] = 11.0 * 2700.0;
        let v = violation(s.step(f64::INFINITY));
        assert!(matches!(v.kind, GuardKind::DensityCap { .. }), "{v}");
    }

    #[test]
    fn runaway_speed() {
        let mut s = block(100.0, GuardSettings::default());
        s.step(f64::INFINITY).unwrap();
        // Rigid translation: no deformation, only the speed is wrong.
        for v in &mut s.particles.velocity {
            *v = [5.0e4, 0.0, 0.0];
        }
        let v = violation(s.step(f64::INFINITY));
        assert!(
            matches!(v.kind, GuardKind::Speed { speed, limit }
                if speed > limit && limit > 2.0 * (100.0 + 5000.0)),
            "{v}"
        );
    }

    #[test]
    fn time_step_floor() {
        let guards = GuardSettings {
            dt_floor: 0.1,
            ..GuardSettings::default()
        };
        let mut s = block(0.0, guards);
        s.step(f64::INFINITY).unwrap();
        // A hot particle: its sound speed, and with it the CFL step, goes up a hundredfold.
        let i = index(&s, 50);
        s.particles.internal_energy[i] = 1.0e12;
        let v = violation(s.step(f64::INFINITY));
        assert!(
            matches!(v.kind, GuardKind::TimeStep { dt, limit } if dt < limit),
            "{v}"
        );
        assert_eq!(v.culprit, hvi_case::guards::Culprit::Particle(50));
        assert_eq!(v.step, 1, "the state before the step that cannot be taken");
    }

    #[test]
    fn neighbour_cap() {
        let guards = GuardSettings {
            max_neighbours: 40,
            ..GuardSettings::default()
        };
        let v = violation(block(0.0, guards).step(f64::INFINITY));
        assert!(
            matches!(v.kind, GuardKind::Neighbours { count, limit: 40 } if count > 40),
            "{v}"
        );
        // The 6³ block has at most 57 neighbours within 2h = 2.4 Δx.
        let guards = GuardSettings {
            max_neighbours: 60,
            ..GuardSettings::default()
        };
        block(0.0, guards).step(f64::INFINITY).unwrap();
    }

    #[test]
    fn energy_growth_names_the_most_energetic_particle() {
        let mut s = block(100.0, GuardSettings::default());
        let first = s.step(f64::INFINITY).unwrap().energies.total();
        // 5 % of the total energy appears in one particle.
        let i = index(&s, 77);
        s.particles.internal_energy[i] += 0.05 * first / s.particles.mass[i];
        let v = violation(s.step(f64::INFINITY));
        match v.kind {
            GuardKind::EnergyGrowth {
                initial,
                total,
                limit,
            } => {
                assert_eq!(initial, first);
                assert!(total > initial * (1.0 + limit));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(v.culprit, hvi_case::guards::Culprit::Particle(77));
    }

    #[test]
    fn energy_guard_is_off_once_external_forces_act() {
        let mut s = block(100.0, GuardSettings::default());
        s.step(f64::INFINITY).unwrap();
        s.add_external_force(0, [1.0, 0.0, 0.0]);
        s.step(f64::INFINITY).unwrap();
        let i = index(&s, 77);
        s.particles.internal_energy[i] += 1.0e6;
        s.step(f64::INFINITY).unwrap();
    }
}
