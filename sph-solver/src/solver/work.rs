//! The compatible energy equation (`sph.energy_equation = "compatible"`, see
//! [`hvi_case::EnergyEquation`]): each kick's work booked into the internal energy over
//! the force pass's own pairs.
//!
//! The kick of step n changes ½ mᵢ |vᵢ|² by mᵢ κⁿ v̄ᵢ·aᵢ with v̄ = ½(v^{n−½} + v^{n+½}).
//! The work pass ([`crate::forces::work_power`]) splits Σᵢ mᵢ v̄ᵢ·aᵢ between the two
//! particles of each pair, so that eᵢ ← eᵢ + κⁿ Pᵢ gives the internal energy exactly what
//! the kinetic energy lost. It needs the neighbour list, positions xⁿ and stresses σⁿ of
//! the force pass, which the entries still hold after the kick: the drift has moved only
//! the particle arrays.

use super::Solver;
use crate::forces::work_power;
use crate::kernel::CubicSpline;
use hvi_case::{EnergyEquation, KernelKind};

/// Scratch of the work pass, empty under the mid-step energy equation.
#[derive(Debug, Default)]
pub(super) struct WorkBooking {
    /// v^{n−½} of every particle, kept before the kick.
    previous_velocity: Vec<[f64; 3]>,
    /// v̄ of every entry, ghosts mirrored.
    mean_velocity: Vec<[f64; 3]>,
    /// Pᵢ of every real entry (W/kg).
    power: Vec<f64>,
}

impl Solver {
    pub(super) fn compatible_energy(&self) -> bool {
        self.settings.energy_equation == EnergyEquation::Compatible
    }

    /// Keeps v^{n−½} for [`book_kick_work`](Self::book_kick_work).
    pub(super) fn keep_previous_velocity(&mut self) {
        let work = &mut self.work;
        work.previous_velocity.clear();
        work.previous_velocity
            .extend_from_slice(&self.particles.velocity);
    }

    /// After the kick of `dt_kick` (s): books its work into the internal energy, which
    /// then sits at the half step n + ½.
    pub(super) fn book_kick_work(&mut self, dt_kick: f64) {
        let entries = &self.entries;
        let n_real = entries.n_real;
        let p = &mut self.particles;
        let work = &mut self.work;
        work.mean_velocity.clear();
        work.mean_velocity.extend(
            p.velocity[..n_real]
                .iter()
                .zip(&work.previous_velocity)
                .zip(&p.active)
                .map(|((v, u), &active)| {
                    if active {
                        std::array::from_fn(|k| 0.5 * (v[k] + u[k]))
                    } else {
                        [0.0; 3]
                    }
                }),
        );
        for &(source, axis) in &entries.ghost_source {
            let mut v = work.mean_velocity[source as usize];
            v[axis as usize] = -v[axis as usize];
            work.mean_velocity.push(v);
        }
        work.power.resize(n_real, 0.0);
        let (grid, list, constants) = (&self.grid, &self.list, &self.constants);
        let (mean_velocity, power) = (&work.mean_velocity, &mut work.power);
        self.pool.install(|| match self.settings.kernel {
            KernelKind::CubicSpline => {
                work_power::<CubicSpline>(grid, list, entries, constants, mean_velocity, power)
            }
        });
        for ((e, &power), &active) in p
            .internal_energy
            .iter_mut()
            .zip(power.iter())
            .zip(&p.active)
        {
            if active {
                *e += dt_kick * power;
            }
        }
    }
}
