//! The two SPH pair passes of a step, over one neighbour list.
//!
//! For particle i with neighbours j (h̄ = (hᵢ + hⱼ)/2, ∇ᵢW = ∇ᵢW(xᵢ − xⱼ, h̄)), with
//! Aᵢⱼ = σᵢ/ρᵢ² + σⱼ/ρⱼ² + fᵢⱼⁿ (Rᵢ + Rⱼ) − Πᵢⱼ I:
//!
//! *Deformation pass* (velocities at the half step, stress of the previous step, pair
//! geometry on the mid-step configuration x^{n−½}: xᵢⱼ is taken as xᵢⱼⁿ − ½Δt vᵢⱼ^{n−½},
//! as central-difference FE codes take the strain increment on the mid-step
//! configuration):
//! - dρᵢ/dt = Σⱼ mⱼ vᵢⱼ·∇ᵢW (continuity, `sph.continuity = "mass"`, the default), or
//!   −ρᵢ tr Lᵢ (`"volume"` and `"denser_volume"`; see `hvi_case::Continuity`)
//! - Lᵢ = ∂v/∂x = Σⱼ Vⱼ (vⱼ − vᵢ) ⊗ ∇ᵢW with the pair volume Vⱼ = mⱼ/ρⱼ, or
//!   mⱼ/max(ρᵢ, ρⱼ) under `"denser_volume"`
//! - Gᵢ = Σⱼ mⱼ (vⱼ − vᵢ) ⊗ ∇ᵢW, so that the stress work is deᵢ/dt = (σᵢ/ρᵢ²) : Gᵢ: summed
//!   over particles it equals the work of the stress part of the pair forces exactly
//!   (Libersky & Petschek 1991), and the solver evaluates it with the mid-step stress
//! - the heating by artificial viscosity and artificial stress, −½ Σⱼ mⱼ vᵢⱼ·Eᵢⱼ·∇ᵢW with
//!   Eᵢⱼ = fᵢⱼⁿ (Rᵢ + Rⱼ) − Πᵢⱼ I, shared equally between the pair (Monaghan 1992; Gray,
//!   Monaghan & Swift 2001), here with half the artificial-stress part (R of step n − 1)
//!
//! *Force pass* (stress of the current step):
//! - dvᵢ/dt = Σⱼ mⱼ Aᵢⱼ·∇ᵢW (Libersky & Petschek 1991 stress form)
//! - the other half of the artificial-stress heating, with R of step n and the same
//!   velocities, so that over the step the heating takes the mid-step R^{n−½}, as the
//!   stress work takes σ^{n−½}. The forces aⁿ⁻¹ and aⁿ that bracket the step carry Rⁿ⁻¹
//!   and Rⁿ; heating with Rⁿ⁻¹ alone leaves their work unbalanced by
//!   ½Δt Σ mᵢ vᵢ·(a_R(Rⁿ) − a_R(Rⁿ⁻¹)), a positive quadratic form in the velocity that
//!   accumulates: a first-order secular energy growth (6.6 % in 2700 steps of a 2 m/s
//!   elastic pulse at Courant number 0.3, 2.2 % at 0.1; 0.06 % without artificial
//!   stress).
//!
//! Why mid-step: the kick's work over a step pairs v^{n−½} with the forces of the two
//! configurations xⁿ⁻¹ and xⁿ around it, so the stress work balances it only when its
//! kernel gradients sit between them. With the gradients at xⁿ every particle that a
//! shock compresses gained energy in proportion to Δt (sphere on plate at 3 km/s, 0.4 µs:
//! +0.78 % at Courant number 0.5, +0.40 % at 0.25; now −0.25 % and −0.13 %). Pairs are
//! taken from the neighbour list of xⁿ: a pair that separates into the support over the
//! half step is missed where the kernel gradient is nearly zero.
//!
//! *Work pass* (`sph.energy_equation = "compatible"` only; after the kick, over the force
//! pass's pairs, positions, stresses and velocities): the power that books the kick's
//! work into the internal energy, with v̄ᵢⱼ = v̄ᵢ − v̄ⱼ and v̄ = ½(v^{n−½} + v^{n+½}),
//! - Pᵢ = −Σⱼ mⱼ v̄ᵢⱼ·(σᵢ/ρᵢ²)·∇ᵢW − ½ Σⱼ mⱼ v̄ᵢⱼ·Eᵢⱼ·∇ᵢW (W/kg).
//!
//! With ∇ᵢWᵢⱼ = −∇ⱼWⱼᵢ and Eᵢⱼ = Eⱼᵢ, Σᵢ mᵢ Pᵢ = −Σᵢ mᵢ v̄ᵢ·aᵢ: times the kick's step it is
//! minus the change of Σ ½ mᵢ |vᵢ|², exactly (Owen 2014, "A compatibly differenced total
//! energy conserving form of SPH").
//!
//! Πᵢⱼ = (−α c̄ μᵢⱼ + β μᵢⱼ²)/ρ̄ for vᵢⱼ·xᵢⱼ < 0, μᵢⱼ = h̄ vᵢⱼ·xᵢⱼ/(rᵢⱼ² + 0.01 h̄²)
//! (Monaghan 1992); artificial stress Rᵢ = −ε σ⁺ᵢ/ρᵢ² from the tensile principal stresses
//! with fᵢⱼ = W(r)/W(Δp), Δp = h̄/h_factor (Monaghan 2000; Gray, Monaghan & Swift 2001).
//!
//! Each particle gathers its own sums (no scatter), so results do not depend on how the
//! particles are split between threads.

use hvi_materials::Sym3;
use rayon::prelude::*;

use crate::kernel::Kernel;
use crate::neighbours::{Entries, NeighbourData, NeighbourGrid, NeighbourList};

/// Deformation rates of one particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DeformationRates {
    /// dρ/dt = −tr G (kg/m³/s), the mass form of the continuity equation.
    pub density_rate: f64,
    /// L = ∂v/∂x (1/s).
    pub velocity_gradient: [[f64; 3]; 3],
    /// G = Σ mⱼ (vⱼ − vᵢ) ⊗ ∇ᵢW (kg/m³/s); the stress work rate is (σ/ρ²) : G.
    pub mass_weighted_gradient: [[f64; 3]; 3],
    /// Heating by artificial viscosity and half the artificial-stress heating, with R of
    /// the previous step (J/kg/s).
    pub dissipation_rate: f64,
}

/// Force-pass results of one particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceRates {
    /// dv/dt (m/s²).
    pub acceleration: [f64; 3],
    /// max over neighbours of |μᵢⱼ| (m/s), for the viscous time-step limit.
    pub mu_max: f64,
    /// Number of neighbours within the support.
    pub neighbours: u32,
    /// The other half of the artificial-stress heating, with R of this step (J/kg/s).
    pub artificial_stress_heating: f64,
}

/// Constants of the pair loops.
#[derive(Clone, Copy, Debug)]
pub struct PairConstants {
    pub viscosity_alpha: f64,
    pub viscosity_beta: f64,
    /// Artificial-stress exponent n; the term is skipped when `artificial_stress_on` is false.
    pub artificial_stress_exponent: f64,
    pub artificial_stress_on: bool,
    /// Kernel shape at the reference spacing, `K::shape(1/h_factor)`.
    pub reference_shape: f64,
    /// Factor on every kernel gradient (1/κ of the lattice normalisation, or 1).
    pub gradient_scale: f64,
    /// The pair geometry is taken at xᵢⱼ + `relative_position_shift` vᵢⱼ (s): −½Δt in
    /// the deformation pass (the mid-step configuration x^{n−½}), 0 in the force pass.
    pub relative_position_shift: f64,
    /// Each pair's volume in the velocity gradient is mⱼ/max(ρᵢ, ρⱼ) instead of mⱼ/ρⱼ
    /// (`hvi_case::Continuity::DenserVolume`).
    pub volume_at_denser_density: bool,
}

/// The geometry and the artificial parts of one pair: the viscous pressure Πᵢⱼ and the
/// artificial stress fᵢⱼⁿ (Rᵢ + Rⱼ).
struct Pair {
    gradient: [f64; 3],
    relative_velocity: [f64; 3],
    viscous_pressure: f64,
    artificial_stress: Sym3,
    mu: f64,
}

impl Pair {
    /// vᵢⱼ·(fᵢⱼⁿ (Rᵢ + Rⱼ))·∇ᵢW: times mⱼ, the pair's artificial-stress power per unit
    /// mass of i (W/kg).
    #[inline(always)]
    fn artificial_stress_power(&self) -> f64 {
        let v = &self.relative_velocity;
        let rg = sym_times(&self.artificial_stress, &self.gradient);
        v[0] * rg[0] + v[1] * rg[1] + v[2] * rg[2]
    }
}

#[inline(always)]
fn pair<K: Kernel, const INTEGRAL: bool>(
    pi: &[f64; 4],
    di: &NeighbourData,
    pj: &[f64; 4],
    dj: &NeighbourData,
    k: &PairConstants,
) -> Pair {
    let v = [
        di.velocity[0] - dj.velocity[0],
        di.velocity[1] - dj.velocity[1],
        di.velocity[2] - dj.velocity[2],
    ];
    let s = k.relative_position_shift;
    let dx = [
        pi[0] - pj[0] + s * v[0],
        pi[1] - pj[1] + s * v[1],
        pi[2] - pj[2] + s * v[2],
    ];
    let r2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
    let h = 0.5 * (pi[3] + pj[3]);
    let r = r2.sqrt();
    let f = K::gradient_factor(r, h) * k.gradient_scale;
    let gradient = [dx[0] * f, dx[1] * f, dx[2] * f];
    let vdotx = v[0] * dx[0] + v[1] * dx[1] + v[2] * dx[2];
    let mut a: Sym3 = [0.0; 6];
    let mut mu = 0.0;
    let mut viscous_pressure = 0.0;
    if vdotx < 0.0 {
        mu = h * vdotx / (r2 + 0.01 * h * h);
        let c_bar = 0.5 * (di.sound_speed + dj.sound_speed);
        let rho_bar = 0.5 * (di.density + dj.density);
        viscous_pressure = (-k.viscosity_alpha * c_bar * mu + k.viscosity_beta * mu * mu) / rho_bar;
    }
    if k.artificial_stress_on && (di.tension || dj.tension) {
        let ratio = K::shape(r / h) / k.reference_shape;
        let fn_ = if INTEGRAL {
            integer_power(ratio, k.artificial_stress_exponent as u32)
        } else {
            ratio.powf(k.artificial_stress_exponent)
        };
        for c in 0..6 {
            a[c] += fn_ * (di.artificial_stress[c] + dj.artificial_stress[c]);
        }
    }
    Pair {
        gradient,
        relative_velocity: v,
        viscous_pressure,
        artificial_stress: a,
        mu,
    }
}

/// xⁿ by squaring, inlined (`powi` is an out-of-line call in the hot loop).
#[inline(always)]
fn integer_power(x: f64, n: u32) -> f64 {
    let (mut base, mut e, mut acc) = (x, n, 1.0);
    while e > 0 {
        if e & 1 == 1 {
            acc *= base;
        }
        base *= base;
        e >>= 1;
    }
    acc
}

#[inline(always)]
fn sym_times(s: &Sym3, g: &[f64; 3]) -> [f64; 3] {
    [
        s[0] * g[0] + s[3] * g[1] + s[5] * g[2],
        s[3] * g[0] + s[1] * g[1] + s[4] * g[2],
        s[5] * g[0] + s[4] * g[1] + s[2] * g[2],
    ]
}

fn for_each_particle<T: Send + Default>(
    out: &mut [T],
    entries: &Entries,
    constants: &PairConstants,
    f: impl Fn(usize, bool) -> T + Sync,
) {
    let integral = constants.artificial_stress_exponent.fract() == 0.0;
    out.par_iter_mut()
        .with_min_len(256)
        .enumerate()
        .for_each(|(i, o)| {
            *o = if entries.included[i] {
                f(i, integral)
            } else {
                T::default()
            };
        });
}

/// Continuity, velocity gradient and energy rates of every included real entry.
pub fn deformation_rates<K: Kernel>(
    grid: &NeighbourGrid,
    list: &NeighbourList,
    entries: &Entries,
    constants: &PairConstants,
    out: &mut [DeformationRates],
) {
    for_each_particle(out, entries, constants, |i, integral| {
        if integral {
            particle_deformation::<K, true>(i, grid, list, entries, constants)
        } else {
            particle_deformation::<K, false>(i, grid, list, entries, constants)
        }
    });
}

#[inline(always)]
fn particle_deformation<K: Kernel, const INTEGRAL: bool>(
    i: usize,
    grid: &NeighbourGrid,
    list: &NeighbourList,
    entries: &Entries,
    k: &PairConstants,
) -> DeformationRates {
    let (pi, di) = (&entries.position[i], &entries.data[i]);
    let mut out = DeformationRates::default();
    for &s in list.of(i) {
        let dj = &grid.sorted_data[s as usize];
        let p = pair::<K, INTEGRAL>(pi, di, &grid.sorted_position[s as usize], dj, k);
        let (g, v) = (p.gradient, p.relative_velocity);
        let m = dj.mass;
        let viscous_power = -p.viscous_pressure * (v[0] * g[0] + v[1] * g[1] + v[2] * g[2]);
        out.dissipation_rate -= 0.5 * m * (viscous_power + 0.5 * p.artificial_stress_power());
        let w = if k.volume_at_denser_density {
            m / dj.density.max(di.density)
        } else {
            m / dj.density
        };
        for a in 0..3 {
            for b in 0..3 {
                out.velocity_gradient[a][b] -= w * v[a] * g[b];
                out.mass_weighted_gradient[a][b] -= m * v[a] * g[b];
            }
        }
    }
    let g = &out.mass_weighted_gradient;
    out.density_rate = -(g[0][0] + g[1][1] + g[2][2]);
    out
}

/// The work power Pᵢ (W/kg, module docs) of every included real entry; `mean_velocity` holds
/// v̄ for every entry, ghosts mirrored.
pub fn work_power<K: Kernel>(
    grid: &NeighbourGrid,
    list: &NeighbourList,
    entries: &Entries,
    constants: &PairConstants,
    mean_velocity: &[[f64; 3]],
    out: &mut [f64],
) {
    for_each_particle(out, entries, constants, |i, integral| {
        if integral {
            particle_work_power::<K, true>(i, grid, list, entries, constants, mean_velocity)
        } else {
            particle_work_power::<K, false>(i, grid, list, entries, constants, mean_velocity)
        }
    });
}

#[inline(always)]
fn particle_work_power<K: Kernel, const INTEGRAL: bool>(
    i: usize,
    grid: &NeighbourGrid,
    list: &NeighbourList,
    entries: &Entries,
    k: &PairConstants,
    mean_velocity: &[[f64; 3]],
) -> f64 {
    let (pi, di) = (&entries.position[i], &entries.data[i]);
    let vi = mean_velocity[i];
    let mut power = 0.0;
    for &s in list.of(i) {
        let dj = &grid.sorted_data[s as usize];
        let p = pair::<K, INTEGRAL>(pi, di, &grid.sorted_position[s as usize], dj, k);
        let vj = mean_velocity[grid.sorted_entry[s as usize] as usize];
        let v = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
        let mut a = p.artificial_stress;
        for c in 0..3 {
            a[c] -= p.viscous_pressure;
        }
        for c in 0..6 {
            a[c] = di.stress_term[c] + 0.5 * a[c];
        }
        let ag = sym_times(&a, &p.gradient);
        power -= dj.mass * (v[0] * ag[0] + v[1] * ag[1] + v[2] * ag[2]);
    }
    power
}

/// Accelerations of every included real entry.
pub fn accelerations<K: Kernel>(
    grid: &NeighbourGrid,
    list: &NeighbourList,
    entries: &Entries,
    constants: &PairConstants,
    out: &mut [ForceRates],
) {
    for_each_particle(out, entries, constants, |i, integral| {
        if integral {
            particle_acceleration::<K, true>(i, grid, list, entries, constants)
        } else {
            particle_acceleration::<K, false>(i, grid, list, entries, constants)
        }
    });
}

#[inline(always)]
fn particle_acceleration<K: Kernel, const INTEGRAL: bool>(
    i: usize,
    grid: &NeighbourGrid,
    list: &NeighbourList,
    entries: &Entries,
    k: &PairConstants,
) -> ForceRates {
    let (pi, di) = (&entries.position[i], &entries.data[i]);
    let mut out = ForceRates::default();
    let neighbours = list.of(i);
    out.neighbours = neighbours.len() as u32;
    for &s in neighbours {
        let dj = &grid.sorted_data[s as usize];
        let p = pair::<K, INTEGRAL>(pi, di, &grid.sorted_position[s as usize], dj, k);
        out.artificial_stress_heating -= 0.25 * dj.mass * p.artificial_stress_power();
        let mut a = p.artificial_stress;
        for c in 0..3 {
            a[c] -= p.viscous_pressure;
        }
        for c in 0..6 {
            a[c] += di.stress_term[c] + dj.stress_term[c];
        }
        let ag = sym_times(&a, &p.gradient);
        for c in 0..3 {
            out.acceleration[c] += dj.mass * ag[c];
        }
        out.mu_max = out.mu_max.max(-p.mu);
    }
    out
}
