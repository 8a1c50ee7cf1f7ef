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
//! Every term above is the same for both particles of a pair up to the signs of vᵢⱼ and
//! ∇ᵢW (∇ⱼW(xⱼ − xᵢ) = −∇ᵢW(xᵢ − xⱼ) exactly in floating point, as are xⱼᵢ = −xᵢⱼ and
//! vⱼᵢ = −vᵢⱼ, and h̄, c̄, ρ̄, fᵢⱼ, Rᵢ + Rⱼ are symmetric sums): a mutual pair of the
//! [`NeighbourList`] is evaluated once and adds its share to both particles, each with
//! the other's mass, volume and σ/ρ². Each block of particles is one task, the only
//! writer of its particles' sums, and adds a particle's shares in a fixed order (those
//! of the rows before it in the block, then its own row's), so results do not depend on
//! how the blocks are split between threads.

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
    /// Linear artificial-viscosity coefficient α (–) of Πᵢⱼ = (−α c̄ μᵢⱼ + β μᵢⱼ²)/ρ̄
    /// (Monaghan 1992).
    pub viscosity_alpha: f64,
    /// Quadratic artificial-viscosity coefficient β of Πᵢⱼ (–).
    pub viscosity_beta: f64,
    /// Artificial-stress exponent n; the term is skipped when `artificial_stress_on` is false.
    pub artificial_stress_exponent: f64,
    /// Whether the artificial stress is on (its coefficient ε is non-zero).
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

/// The first stage of a pair: the relative position and velocity, the distance and the
/// two divisions, which the rest of the pair waits on. The pair loops take a
/// [batch](PAIR_BATCH) of pairs through this stage before the rest, so that the
/// processor overlaps the square roots and divisions of several pairs instead of
/// waiting on each (one pair's code alone nearly fills its reorder window).
#[derive(Clone, Copy, Debug, Default)]
struct Geometry {
    /// vᵢ − vⱼ (m/s).
    relative_velocity: [f64; 3],
    /// xᵢⱼ on the pass's configuration (m).
    dx: [f64; 3],
    /// h̄ (m).
    h: f64,
    /// rᵢⱼ (m).
    r: f64,
    /// rᵢⱼ held off zero, max(r, 10⁻⁹ h̄) (m).
    r_held: f64,
    /// 1/(h̄ r_held) (1/m²).
    inv_hr: f64,
    /// ρ̄ (kg/m³).
    rho_bar: f64,
    /// D = r² + 0.01 h̄² (m²).
    softened: f64,
    /// 1/(D ρ̄) (m/kg).
    inv_softened_rho: f64,
}

/// Pairs per batch of the pair loops (see [`Geometry`]).
const PAIR_BATCH: usize = 8;

/// Calls `visit(n, slot, geometry)` for the pairs of `row` (the slots of particle i at
/// `pi` with `di`) in order, n counting from 0, each batch's geometry computed first.
#[inline(always)]
fn for_each_pair(
    row: &[u32],
    pi: &[f64; 4],
    di: &NeighbourData,
    grid: &NeighbourGrid,
    k: &PairConstants,
    mut visit: impl FnMut(usize, usize, &Geometry),
) {
    let mut batch = [Geometry::default(); PAIR_BATCH];
    for (b, chunk) in row.chunks(PAIR_BATCH).enumerate() {
        for (g, &s) in batch.iter_mut().zip(chunk) {
            let (pj, dj) = (
                &grid.sorted_position[s as usize],
                &grid.sorted_data[s as usize],
            );
            *g = geometry(pi, di, pj, dj, k);
        }
        for (m, (&s, g)) in chunk.iter().zip(&batch).enumerate() {
            visit(b * PAIR_BATCH + m, s as usize, g);
        }
    }
}

#[inline(always)]
fn geometry(
    pi: &[f64; 4],
    di: &NeighbourData,
    pj: &[f64; 4],
    dj: &NeighbourData,
    k: &PairConstants,
) -> Geometry {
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
    // 1/h and 1/r from one division, 1/(h r); r is held off zero (coincident particles,
    // whose gradient vanishes with xᵢⱼ) so that 1/h stays finite.
    let r_held = r.max(1e-9 * h);
    let inv_hr = 1.0 / (h * r_held);
    // μ and Π from one division, 1/(D ρ̄) with D = r² + 0.01 h̄².
    let rho_bar = 0.5 * (di.density + dj.density);
    let softened = r2 + 0.01 * h * h;
    let inv_softened_rho = 1.0 / (softened * rho_bar);
    Geometry {
        relative_velocity: v,
        dx,
        h,
        r,
        r_held,
        inv_hr,
        rho_bar,
        softened,
        inv_softened_rho,
    }
}

/// One pair in one go (the tests' full gather).
#[cfg(test)]
fn pair<K: Kernel, const INTEGRAL: bool>(
    pi: &[f64; 4],
    di: &NeighbourData,
    pj: &[f64; 4],
    dj: &NeighbourData,
    k: &PairConstants,
) -> Pair {
    pair_from::<K, INTEGRAL>(&geometry(pi, di, pj, dj, k), di, dj, k)
}

/// The rest of a pair from its [`Geometry`].
#[inline(always)]
fn pair_from<K: Kernel, const INTEGRAL: bool>(
    g: &Geometry,
    di: &NeighbourData,
    dj: &NeighbourData,
    k: &PairConstants,
) -> Pair {
    let Geometry {
        relative_velocity: v,
        dx,
        h,
        r,
        r_held,
        inv_hr,
        rho_bar,
        softened,
        inv_softened_rho: inv,
    } = *g;
    let inv_h = r_held * inv_hr;
    let q = r * inv_h;
    let f = K::gradient_factor_of(q, inv_h, h * h * inv_hr) * k.gradient_scale;
    let gradient = [dx[0] * f, dx[1] * f, dx[2] * f];
    let vdotx = v[0] * dx[0] + v[1] * dx[1] + v[2] * dx[2];
    let mut a: Sym3 = [0.0; 6];
    // μ and Π computed for every pair and kept for approaching ones (Π is then zero for
    // the others), without a branch.
    let c_bar = 0.5 * (di.sound_speed + dj.sound_speed);
    let mu = if vdotx < 0.0 {
        h * vdotx * rho_bar * inv
    } else {
        0.0
    };
    let viscous_pressure =
        mu * (-k.viscosity_alpha * c_bar + k.viscosity_beta * mu) * (softened * inv);
    if k.artificial_stress_on && (di.tension || dj.tension) {
        let ratio = K::shape(q) / k.reference_shape;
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

/// Runs `pass` on every block of the list (module docs, [`NeighbourList`]) with that
/// block's slice of `out`, zeroed; one task per block.
fn for_each_block<T: Send + Default>(
    out: &mut [T],
    list: &NeighbourList,
    constants: &PairConstants,
    pass: impl Fn(usize, &mut [T], bool) + Sync,
) {
    let integral = constants.artificial_stress_exponent.fract() == 0.0;
    let block = list.block();
    out.par_chunks_mut(block).enumerate().for_each(|(b, sums)| {
        sums.iter_mut().for_each(|o| *o = T::default());
        pass(b * block, sums, integral);
    });
}

/// What every block of a pass reads.
#[derive(Clone, Copy)]
struct PassInputs<'a> {
    grid: &'a NeighbourGrid,
    list: &'a NeighbourList,
    entries: &'a Entries,
    k: &'a PairConstants,
}

/// Defines `$run`, which runs the block function `$body` for an integral or fractional
/// artificial-stress exponent.
macro_rules! pass_variants {
    ($body:ident, $run:ident, $sum:ty $(, $extra:ident: $extra_ty:ty)*) => {
        fn $run<K: Kernel>(
            first: usize,
            sums: &mut [$sum],
            pass: &PassInputs<'_>,
            integral: bool,
            $($extra: $extra_ty,)*
        ) {
            if integral {
                $body::<K, true>(first, sums, pass, $($extra,)*)
            } else {
                $body::<K, false>(first, sums, pass, $($extra,)*)
            }
        }
    };
}

pass_variants!(block_deformation, run_deformation, DeformationRates);
pass_variants!(block_acceleration, run_acceleration, ForceRates);
pass_variants!(
    block_work_power,
    run_work_power,
    f64,
    mean_velocity: &[[f64; 3]]
);

/// The pair volumes of the velocity gradient, (Vⱼ for i, Vᵢ for j): mⱼ/ρⱼ and mᵢ/ρᵢ, or
/// mⱼ/max(ρᵢ, ρⱼ) and mᵢ/max(ρᵢ, ρⱼ) (one division).
#[inline(always)]
fn pair_volumes(k: &PairConstants, di: &NeighbourData, dj: &NeighbourData) -> (f64, f64) {
    if k.volume_at_denser_density {
        let inv = 1.0 / dj.density.max(di.density);
        (dj.mass * inv, di.mass * inv)
    } else {
        (dj.mass / dj.density, di.mass / di.density)
    }
}

impl DeformationRates {
    /// Adds one pair's share: `product` = vᵢⱼ ⊗ ∇ᵢW, which both particles of a pair share
    /// (both factors change sign), `volume` and `mass` the partner's, `dissipation` the
    /// pair's viscous plus half artificial-stress power.
    #[inline(always)]
    fn add_pair(&mut self, product: &[[f64; 3]; 3], volume: f64, mass: f64, dissipation: f64) {
        self.dissipation_rate -= 0.5 * mass * dissipation;
        for a in 0..3 {
            for b in 0..3 {
                self.velocity_gradient[a][b] -= volume * product[a][b];
                self.mass_weighted_gradient[a][b] -= mass * product[a][b];
            }
        }
    }

    fn add(&mut self, other: &Self) {
        self.dissipation_rate += other.dissipation_rate;
        for a in 0..3 {
            for b in 0..3 {
                self.velocity_gradient[a][b] += other.velocity_gradient[a][b];
                self.mass_weighted_gradient[a][b] += other.mass_weighted_gradient[a][b];
            }
        }
    }
}

/// Continuity, velocity gradient and energy rates of every included real entry.
pub fn deformation_rates<K: Kernel>(
    grid: &NeighbourGrid,
    list: &NeighbourList,
    entries: &Entries,
    constants: &PairConstants,
    out: &mut [DeformationRates],
) {
    let pass = PassInputs {
        grid,
        list,
        entries,
        k: constants,
    };
    for_each_block(out, list, constants, |first, sums, integral| {
        run_deformation::<K>(first, sums, &pass, integral)
    });
}

/// The deformation pass over the block of particles `first..first + sums.len()`. One
/// loop over each row (its mutual pairs first, which also add to the partner), so that
/// the pair code is inlined once and the row's sums stay in registers.
#[inline(always)]
fn block_deformation<K: Kernel, const INTEGRAL: bool>(
    first: usize,
    sums: &mut [DeformationRates],
    pass: &PassInputs<'_>,
) {
    let PassInputs {
        grid,
        list,
        entries,
        k,
    } = *pass;
    for i in first..first + sums.len() {
        let (pi, di) = (&entries.position[i], &entries.data[i]);
        let mutual = list.row(i).0.len();
        let mut own = DeformationRates::default();
        for_each_pair(list.of(i), pi, di, grid, k, |n, s, geometry| {
            let dj = &grid.sorted_data[s];
            let p = pair_from::<K, INTEGRAL>(geometry, di, dj, k);
            let (g, v) = (p.gradient, p.relative_velocity);
            let viscous_power = -p.viscous_pressure * (v[0] * g[0] + v[1] * g[1] + v[2] * g[2]);
            let dissipation = viscous_power + 0.5 * p.artificial_stress_power();
            let product: [[f64; 3]; 3] =
                std::array::from_fn(|a| std::array::from_fn(|b| v[a] * g[b]));
            let (volume_j, volume_i) = pair_volumes(k, di, dj);
            own.add_pair(&product, volume_j, dj.mass, dissipation);
            if n < mutual {
                let j = grid.sorted_entry[s] as usize;
                sums[j - first].add_pair(&product, volume_i, di.mass, dissipation);
            }
        });
        sums[i - first].add(&own);
    }
    for o in sums.iter_mut() {
        let g = &o.mass_weighted_gradient;
        o.density_rate = -(g[0][0] + g[1][1] + g[2][2]);
    }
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
    let pass = PassInputs {
        grid,
        list,
        entries,
        k: constants,
    };
    for_each_block(out, list, constants, |first, sums, integral| {
        run_work_power::<K>(first, sums, &pass, integral, mean_velocity)
    });
}

/// mⱼ v̄ᵢⱼ·((σ/ρ²) + ½Eᵢⱼ)·∇ᵢW for the σ/ρ² of one side of the pair (`stress_term`), `half_e`
/// = ½Eᵢⱼ; with both particles' signs of v̄ᵢⱼ and ∇ᵢW the same for either side.
#[inline(always)]
fn work_share(stress_term: &Sym3, half_e: &Sym3, gradient: &[f64; 3], v: &[f64; 3]) -> f64 {
    let a: Sym3 = std::array::from_fn(|c| stress_term[c] + half_e[c]);
    let ag = sym_times(&a, gradient);
    v[0] * ag[0] + v[1] * ag[1] + v[2] * ag[2]
}

/// The work pass over the block of particles `first..first + sums.len()` (one loop per
/// row, as [`block_deformation`]).
#[inline(always)]
fn block_work_power<K: Kernel, const INTEGRAL: bool>(
    first: usize,
    sums: &mut [f64],
    pass: &PassInputs<'_>,
    mean_velocity: &[[f64; 3]],
) {
    let PassInputs {
        grid,
        list,
        entries,
        k,
    } = *pass;
    for i in first..first + sums.len() {
        let (pi, di) = (&entries.position[i], &entries.data[i]);
        let vi = mean_velocity[i];
        let mutual = list.row(i).0.len();
        let mut own = 0.0;
        for_each_pair(list.of(i), pi, di, grid, k, |n, s, geometry| {
            let dj = &grid.sorted_data[s];
            let p = pair_from::<K, INTEGRAL>(geometry, di, dj, k);
            let vj = mean_velocity[grid.sorted_entry[s] as usize];
            let v = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
            let mut half_e = p.artificial_stress;
            for c in 0..3 {
                half_e[c] -= p.viscous_pressure;
            }
            let half_e = half_e.map(|e| 0.5 * e);
            own -= dj.mass * work_share(&di.stress_term, &half_e, &p.gradient, &v);
            if n < mutual {
                let j = grid.sorted_entry[s] as usize;
                sums[j - first] -= di.mass * work_share(&dj.stress_term, &half_e, &p.gradient, &v);
            }
        });
        sums[i - first] += own;
    }
}

/// Accelerations of every included real entry.
pub fn accelerations<K: Kernel>(
    grid: &NeighbourGrid,
    list: &NeighbourList,
    entries: &Entries,
    constants: &PairConstants,
    out: &mut [ForceRates],
) {
    let pass = PassInputs {
        grid,
        list,
        entries,
        k: constants,
    };
    for_each_block(out, list, constants, |first, sums, integral| {
        run_acceleration::<K>(first, sums, &pass, integral)
    });
}

impl ForceRates {
    /// Adds one pair's share with the partner's `mass`: `force` = Aᵢⱼ·∇ᵢW seen from this
    /// side, `heating` its artificial-stress power, `mu` the pair's μᵢⱼ.
    #[inline(always)]
    fn add_pair(&mut self, force: &[f64; 3], mass: f64, heating: f64, mu: f64) {
        self.artificial_stress_heating -= 0.25 * mass * heating;
        for c in 0..3 {
            self.acceleration[c] += mass * force[c];
        }
        self.mu_max = self.mu_max.max(-mu);
        self.neighbours += 1;
    }

    fn add(&mut self, other: &Self) {
        self.artificial_stress_heating += other.artificial_stress_heating;
        for c in 0..3 {
            self.acceleration[c] += other.acceleration[c];
        }
        self.mu_max = self.mu_max.max(other.mu_max);
        self.neighbours += other.neighbours;
    }
}

/// The force pass over the block of particles `first..first + sums.len()` (one loop per
/// row, as [`block_deformation`]).
#[inline(always)]
fn block_acceleration<K: Kernel, const INTEGRAL: bool>(
    first: usize,
    sums: &mut [ForceRates],
    pass: &PassInputs<'_>,
) {
    let PassInputs {
        grid,
        list,
        entries,
        k,
    } = *pass;
    for i in first..first + sums.len() {
        let (pi, di) = (&entries.position[i], &entries.data[i]);
        let mutual = list.row(i).0.len();
        let mut own = ForceRates::default();
        for_each_pair(list.of(i), pi, di, grid, k, |n, s, geometry| {
            let dj = &grid.sorted_data[s];
            let p = pair_from::<K, INTEGRAL>(geometry, di, dj, k);
            let heating = p.artificial_stress_power();
            let mut a = p.artificial_stress;
            for c in 0..3 {
                a[c] -= p.viscous_pressure;
            }
            for c in 0..6 {
                a[c] += di.stress_term[c] + dj.stress_term[c];
            }
            let ag = sym_times(&a, &p.gradient);
            own.add_pair(&ag, dj.mass, heating, p.mu);
            if n < mutual {
                let j = grid.sorted_entry[s] as usize;
                sums[j - first].add_pair(&ag.map(|f| -f), di.mass, heating, p.mu);
            }
        });
        sums[i - first].add(&own);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::CubicSpline;
    use crate::neighbours::add_symmetry_ghosts;
    use hvi_case::{Axis, Side, SymmetryPlane};

    /// A jittered 9³ lattice above the symmetry plane x = 0 (with its ghosts), smoothing
    /// lengths, masses, densities, velocities and stresses varying between particles,
    /// every third one in tension.
    fn scene() -> (Entries, f64) {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut random = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let dx = 0.1;
        let mut e = Entries::default();
        for i in 0..9 {
            for j in 0..9 {
                for k in 0..9 {
                    let x = [i, j, k].map(|c| (c as f64 + 0.5 + 0.3 * random()) * dx);
                    e.position
                        .push([x[0], x[1], x[2], 1.2 * dx * (1.0 + 0.3 * random())]);
                    let tension = e.data.len() % 3 == 0;
                    e.data.push(NeighbourData {
                        velocity: [0; 3].map(|_| 100.0 * random()),
                        mass: 1e-3 * (1.0 + 0.2 * random()),
                        density: 2700.0 * (1.0 + 0.2 * random()),
                        sound_speed: 5000.0 * (1.0 + 0.2 * random()),
                        stress_term: [0; 6].map(|_| 10.0 * random()),
                        artificial_stress: [0; 6].map(|_| if tension { random() } else { 0.0 }),
                        part: 0,
                        tension,
                    });
                    e.included.push(true);
                }
            }
        }
        e.included[17] = false;
        e.n_real = e.position.len();
        let h_max = e.position.iter().map(|p| p[3]).fold(0.0, f64::max);
        let plane = SymmetryPlane {
            axis: Axis::X,
            position: 0.0,
            keep: Side::Above,
        };
        add_symmetry_ghosts(&mut e, &[plane], 2.0 * h_max);
        (e, h_max)
    }

    fn constants(shift: f64, denser: bool) -> PairConstants {
        PairConstants {
            viscosity_alpha: 1.0,
            viscosity_beta: 2.0,
            artificial_stress_exponent: 4.0,
            artificial_stress_on: true,
            reference_shape: CubicSpline::shape(1.0 / 1.2),
            gradient_scale: 1.0,
            relative_position_shift: shift,
            volume_at_denser_density: denser,
        }
    }

    struct Passes {
        deformation: Vec<DeformationRates>,
        forces: Vec<ForceRates>,
        work: Vec<f64>,
    }

    fn mean_velocity(entries: &Entries) -> Vec<[f64; 3]> {
        entries
            .data
            .iter()
            .map(|d| d.velocity.map(|v| 0.9 * v))
            .collect()
    }

    fn run_passes(entries: &Entries, h_max: f64, block: usize, threads: usize) -> Passes {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut grid = NeighbourGrid::default();
            grid.build(entries, h_max);
            let mut list = NeighbourList::with_block(block);
            list.build(&grid, entries, CubicSpline::SUPPORT, h_max, None);
            let n = entries.n_real;
            let mut out = Passes {
                deformation: vec![DeformationRates::default(); n],
                forces: vec![ForceRates::default(); n],
                work: vec![0.0; n],
            };
            let (mid_step, now) = (constants(-2e-6, true), constants(0.0, false));
            deformation_rates::<CubicSpline>(
                &grid,
                &list,
                entries,
                &mid_step,
                &mut out.deformation,
            );
            accelerations::<CubicSpline>(&grid, &list, entries, &now, &mut out.forces);
            let v = mean_velocity(entries);
            work_power::<CubicSpline>(&grid, &list, entries, &now, &v, &mut out.work);
            out
        })
    }

    /// Every particle's sums gathered over all its neighbours, each pair evaluated from
    /// the particle's own side (the full-list form the blocks replace).
    fn gathered(entries: &Entries) -> Passes {
        let (mid_step, now) = (constants(-2e-6, true), constants(0.0, false));
        let mean = mean_velocity(entries);
        let n = entries.n_real;
        let mut out = Passes {
            deformation: vec![DeformationRates::default(); n],
            forces: vec![ForceRates::default(); n],
            work: vec![0.0; n],
        };
        for i in (0..n).filter(|&i| entries.included[i]) {
            let (pi, di) = (&entries.position[i], &entries.data[i]);
            for j in (0..entries.position.len()).filter(|&j| j != i && entries.included[j]) {
                let (pj, dj) = (&entries.position[j], &entries.data[j]);
                let r2: f64 = (0..3).map(|c| (pi[c] - pj[c]).powi(2)).sum();
                if r2 >= (pi[3] + pj[3]).powi(2) {
                    continue;
                }
                let p = pair::<CubicSpline, false>(pi, di, pj, dj, &mid_step);
                let (g, v) = (p.gradient, p.relative_velocity);
                let d = &mut out.deformation[i];
                let viscous = -p.viscous_pressure * (0..3).map(|c| v[c] * g[c]).sum::<f64>();
                d.dissipation_rate -= 0.5 * dj.mass * (viscous + 0.5 * p.artificial_stress_power());
                let w = dj.mass / dj.density.max(di.density);
                for a in 0..3 {
                    for b in 0..3 {
                        d.velocity_gradient[a][b] -= w * v[a] * g[b];
                        d.mass_weighted_gradient[a][b] -= dj.mass * v[a] * g[b];
                    }
                }
                let p = pair::<CubicSpline, false>(pi, di, pj, dj, &now);
                let f = &mut out.forces[i];
                f.artificial_stress_heating -= 0.25 * dj.mass * p.artificial_stress_power();
                let mut a = p.artificial_stress;
                for c in 0..3 {
                    a[c] -= p.viscous_pressure;
                }
                let total: Sym3 =
                    std::array::from_fn(|c| a[c] + di.stress_term[c] + dj.stress_term[c]);
                let ag = sym_times(&total, &p.gradient);
                for c in 0..3 {
                    f.acceleration[c] += dj.mass * ag[c];
                }
                f.mu_max = f.mu_max.max(-p.mu);
                f.neighbours += 1;
                let v: [f64; 3] = std::array::from_fn(|c| mean[i][c] - mean[j][c]);
                let work: Sym3 = std::array::from_fn(|c| di.stress_term[c] + 0.5 * a[c]);
                let ag = sym_times(&work, &p.gradient);
                out.work[i] -= dj.mass * (0..3).map(|c| v[c] * ag[c]).sum::<f64>();
            }
            let g = &out.deformation[i].mass_weighted_gradient;
            out.deformation[i].density_rate = -(g[0][0] + g[1][1] + g[2][2]);
        }
        out
    }

    fn flatten(p: &Passes) -> Vec<f64> {
        let mut v = Vec::new();
        for d in &p.deformation {
            v.push(d.density_rate);
            v.push(d.dissipation_rate);
            v.extend(d.velocity_gradient.iter().flatten());
            v.extend(d.mass_weighted_gradient.iter().flatten());
        }
        for f in &p.forces {
            v.extend(f.acceleration);
            v.push(f.artificial_stress_heating);
            v.push(f.mu_max);
            v.push(f.neighbours as f64);
        }
        v.extend(&p.work);
        v
    }

    /// The blocked passes add the same terms as a gather over all neighbours, to
    /// round-off, for any block size (one particle per block: all pairs one-sided).
    #[test]
    fn blocked_passes_match_the_full_gather() {
        let (entries, h_max) = scene();
        let reference = flatten(&gathered(&entries));
        // Each value against the largest of its kind (the 20 values of a particle's
        // deformation rates, the 6 of its force rates, the work power).
        let n = entries.n_real;
        let kind = |k: usize| {
            if k < 20 * n {
                k % 20
            } else if k < 26 * n {
                20 + (k - 20 * n) % 6
            } else {
                26
            }
        };
        let mut largest = [0.0f64; 27];
        for (k, x) in reference.iter().enumerate() {
            largest[kind(k)] = largest[kind(k)].max(x.abs());
        }
        for block in [1, 64, 300, crate::neighbours::PAIR_BLOCK] {
            let got = flatten(&run_passes(&entries, h_max, block, 2));
            assert_eq!(got.len(), reference.len());
            for (k, (a, b)) in got.iter().zip(&reference).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-12 * largest[kind(k)],
                    "block {block}, value {k}: {a} vs {b}"
                );
            }
        }
    }

    /// The same bits on 1, 2, 3 and 4 threads, with several blocks.
    #[test]
    fn blocked_passes_are_the_same_on_any_thread_count() {
        let (entries, h_max) = scene();
        let one = flatten(&run_passes(&entries, h_max, 64, 1));
        for threads in [2, 3, 4] {
            let other = flatten(&run_passes(&entries, h_max, 64, threads));
            assert!(
                one.iter()
                    .zip(&other)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{threads} threads"
            );
        }
    }
}
