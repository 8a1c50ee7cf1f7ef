//! The JSC Whipple equations in the units they are written in: lengths in cm, densities
//! in g/cm³, velocities in km/s, the rear-wall yield stress in ksi and masses in g.
//!
//! These functions are the equations of the [crate documentation](crate) one by one, with
//! their constants named. They do no unit conversion and no input checking; the SI API of
//! [`JscWhipple`](crate::JscWhipple) converts, checks and calls them. The angle enters as
//! `cos_angle`, the cosine of the impact angle after the obliquity limit
//! ([`OBLIQUITY_LIMIT_DEG`]) has been applied.

use crate::whipple::{Formulation, ProjectileMass, ShatterOnset};

/// Pascals per ksi: 1 ksi = 1000 lbf/in² = 1000 × 4.448 221 615 260 5 N / (0.0254 m)²,
/// exact by the definitions of the pound-force and the inch. (pyBLOSSUM multiplies MPa by
/// 0.145038 instead, 1.6 × 10⁻⁶ larger than the exact 0.145 037 738.)
pub const PA_PER_KSI: f64 = 6.894_757_293_168_361e6;

/// Obliquity limit (degrees): impact angles above it are evaluated at it.
pub const OBLIQUITY_LIMIT_DEG: f64 = 65.0;

/// Normal velocity (km/s) at which the hypervelocity regime starts: V_HV = 7 / cos θ.
pub const HYPERVELOCITY_NORMAL_VELOCITY_KM_S: f64 = 7.0;

/// Normal velocity (km/s) of projectile-fragmentation onset for bumpers with
/// t_b/d ≥ [`SHATTER_ONSET_RATIO`] (Piekutowski, as used by Ryan & Christiansen 2011).
pub const SHATTER_ONSET_CAP_KM_S: f64 = 2.6;

/// Coefficient (km/s) of the fragmentation-onset law V_sh = 1.436 (t_b/d)^(−1/3) for thin
/// bumpers, t_b/d < [`SHATTER_ONSET_RATIO`].
pub const SHATTER_ONSET_COEFFICIENT_KM_S: f64 = 1.436;

/// Bumper-thickness-to-projectile-diameter ratio (dimensionless) below which the
/// fragmentation onset follows the thin-bumper law.
pub const SHATTER_ONSET_RATIO: f64 = 0.16;

/// Coefficient of the ballistic (low-velocity) equation. Empirical: it assumes t and d in
/// cm, ρ in g/cm³, V in km/s and σ in ksi (via [`BALLISTIC_REFERENCE_YIELD_KSI`]).
pub const BALLISTIC_COEFFICIENT: f64 = 0.6;

/// Reference yield stress (ksi) of the ballistic equation, the (σ/40)^(1/2) term.
pub const BALLISTIC_REFERENCE_YIELD_KSI: f64 = 40.0;

/// Coefficient of the hypervelocity equation. With t_w, S and d in cm, ρ in g/cm³, V in
/// km/s and σ in ksi it is the Christiansen non-optimum (NNO) rear-wall equation solved
/// for d: 3.918 = (0.16 (π/6)^(1/3))^(−2/3), with [`NNO_WALL_COEFFICIENT`] and the mass
/// of a sphere, m = π d³ ρ / 6 (g).
pub const HYPERVELOCITY_COEFFICIENT: f64 = 3.918;

/// Reference yield stress (ksi) of the hypervelocity and NNO equations, the (σ/70) terms.
pub const HYPERVELOCITY_REFERENCE_YIELD_KSI: f64 = 70.0;

/// Coefficient c_w of the NNO rear-wall equation, 0.16 cm²·s/(g^(2/3)·km).
pub const NNO_WALL_COEFFICIENT: f64 = 0.16;

/// Spacing-to-diameter ratio S/d at and above which the critical bumper ratio is
/// [`CRITICAL_BUMPER_RATIO_FAR`].
pub const SPACING_RATIO_FAR: f64 = 30.0;

/// Spacing-to-diameter ratio S/d at and below which the modified formulation's critical
/// bumper ratio is [`CRITICAL_BUMPER_RATIO_CLOSE`] (linear in S/d between 15 and 30).
pub const SPACING_RATIO_CLOSE: f64 = 15.0;

/// Critical bumper ratio (t_b/d)_crit for a close rear wall, S/d < 30 (S/d ≤ 15 in the
/// modified formulation, where it is multiplied by ρ_p/ρ_b).
pub const CRITICAL_BUMPER_RATIO_CLOSE: f64 = 0.25;

/// Critical bumper ratio (t_b/d)_crit for a far rear wall, S/d ≥ 30 (multiplied by
/// ρ_p/ρ_b in the modified formulation).
pub const CRITICAL_BUMPER_RATIO_FAR: f64 = 0.20;

/// The inputs of the equations in their own units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquationInputs {
    /// Bumper thickness t_b (cm).
    pub bumper_thickness_cm: f64,
    /// Bumper density ρ_b (g/cm³).
    pub bumper_density_g_cm3: f64,
    /// Rear-wall thickness t_w (cm).
    pub rear_wall_thickness_cm: f64,
    /// Rear-wall yield stress σ (ksi).
    pub rear_wall_yield_ksi: f64,
    /// Bumper–rear-wall spacing S (cm).
    pub spacing_cm: f64,
    /// Projectile density ρ_p (g/cm³).
    pub projectile_density_g_cm3: f64,
    /// cos θ_e, the cosine of the impact angle after the obliquity limit (dimensionless).
    pub cos_angle: f64,
}

/// Ballistic (low-velocity) critical diameter (cm) at velocity `v_km_s` (km/s):
///
/// ```text
/// d_c = [ (t_w (σ/40)^(1/2) + t_b) / (0.6 cos^(5/3)θ ρ_p^(1/2) V^(2/3)) ]^(18/19)
/// ```
pub fn ballistic_diameter_cm(i: &EquationInputs, v_km_s: f64) -> f64 {
    (ballistic_numerator(i) / (ballistic_denominator(i) * v_km_s.powf(2.0 / 3.0))).powf(18.0 / 19.0)
}

/// t_w (σ/40)^(1/2) + t_b (cm), the numerator of the ballistic equation.
fn ballistic_numerator(i: &EquationInputs) -> f64 {
    i.rear_wall_thickness_cm * (i.rear_wall_yield_ksi / BALLISTIC_REFERENCE_YIELD_KSI).sqrt()
        + i.bumper_thickness_cm
}

/// 0.6 cos^(5/3)θ ρ_p^(1/2), the velocity-free part of the ballistic denominator.
fn ballistic_denominator(i: &EquationInputs) -> f64 {
    BALLISTIC_COEFFICIENT * i.cos_angle.powf(5.0 / 3.0) * i.projectile_density_g_cm3.sqrt()
}

/// Rear-wall thickness (cm) that the ballistic equation requires to stop a projectile of
/// diameter `d_cm` at `v_km_s` without a bumper, t_w,0 (the ballistic equation solved for
/// t_w with t_b = 0):
///
/// ```text
/// t_w,0 = 0.6 d^(19/18) cos^(5/3)θ ρ_p^(1/2) V^(2/3) / (σ/40)^(1/2)
/// ```
pub fn unshielded_wall_thickness_cm(i: &EquationInputs, d_cm: f64, v_km_s: f64) -> f64 {
    ballistic_denominator(i) * d_cm.powf(19.0 / 18.0) * v_km_s.powf(2.0 / 3.0)
        / (i.rear_wall_yield_ksi / BALLISTIC_REFERENCE_YIELD_KSI).sqrt()
}

/// Projectile mass (g) of diameter `d_cm` used by the NNO equation: π d³ ρ_p / 6 for
/// [`ProjectileMass::Sphere`], π (d/2)³ ρ_p = π d³ ρ_p / 8 for
/// [`ProjectileMass::PyBlossum`].
pub fn projectile_mass_g(i: &EquationInputs, d_cm: f64, mass: ProjectileMass) -> f64 {
    let shape = match mass {
        ProjectileMass::Sphere => std::f64::consts::PI / 6.0,
        ProjectileMass::PyBlossum => std::f64::consts::PI / 8.0,
    };
    shape * d_cm.powi(3) * i.projectile_density_g_cm3
}

/// Rear-wall thickness (cm) that the Christiansen non-optimum (NNO) Whipple equation
/// requires behind an optimum bumper, t_w,NNO:
///
/// ```text
/// t_w,NNO = 0.16 d^(1/2) (ρ_p ρ_b)^(1/6) m_p^(1/3) V cos θ S^(−1/2) (70/σ)^(1/2)
/// ```
pub fn nno_wall_thickness_cm(
    i: &EquationInputs,
    d_cm: f64,
    v_km_s: f64,
    mass: ProjectileMass,
) -> f64 {
    NNO_WALL_COEFFICIENT
        * d_cm.sqrt()
        * (i.projectile_density_g_cm3 * i.bumper_density_g_cm3).powf(1.0 / 6.0)
        * projectile_mass_g(i, d_cm, mass).cbrt()
        * v_km_s
        * i.cos_angle
        / i.spacing_cm.sqrt()
        * (HYPERVELOCITY_REFERENCE_YIELD_KSI / i.rear_wall_yield_ksi).sqrt()
}

/// r_S/D = t_w,0 / t_w,NNO (dimensionless): how much thicker a rear wall must be without a
/// bumper than behind an optimum one, both at `v_km_s`. The yield stress cancels.
pub fn shield_ratio(i: &EquationInputs, d_cm: f64, v_km_s: f64, mass: ProjectileMass) -> f64 {
    unshielded_wall_thickness_cm(i, d_cm, v_km_s) / nno_wall_thickness_cm(i, d_cm, v_km_s, mass)
}

/// Critical bumper-thickness-to-diameter ratio (t_b/d)_crit (dimensionless) for a
/// projectile of diameter `d_cm`:
///
/// ```text
/// Ryan & Christiansen 2011:  0.25 for S/d < 30,  0.20 for S/d ≥ 30
/// modified (2024):           (ρ_p/ρ_b) × { 0.25 for S/d ≤ 15,
///                                          0.25 − 0.05 (S/d − 15)/15 for 15 < S/d < 30,
///                                          0.20 for S/d ≥ 30 }
/// ```
pub fn critical_bumper_ratio(i: &EquationInputs, d_cm: f64, formulation: Formulation) -> f64 {
    let spacing_ratio = i.spacing_cm / d_cm;
    match formulation {
        Formulation::RyanChristiansen2011 => {
            if spacing_ratio >= SPACING_RATIO_FAR {
                CRITICAL_BUMPER_RATIO_FAR
            } else {
                CRITICAL_BUMPER_RATIO_CLOSE
            }
        }
        Formulation::RyanSchonberg2024 => {
            let ratio = if spacing_ratio >= SPACING_RATIO_FAR {
                CRITICAL_BUMPER_RATIO_FAR
            } else if spacing_ratio <= SPACING_RATIO_CLOSE {
                CRITICAL_BUMPER_RATIO_CLOSE
            } else {
                CRITICAL_BUMPER_RATIO_CLOSE
                    - (CRITICAL_BUMPER_RATIO_CLOSE - CRITICAL_BUMPER_RATIO_FAR)
                        * (spacing_ratio - SPACING_RATIO_CLOSE)
                        / (SPACING_RATIO_FAR - SPACING_RATIO_CLOSE)
            };
            ratio * i.projectile_density_g_cm3 / i.bumper_density_g_cm3
        }
    }
}

/// The thin-bumper de-rating factor F2* (dimensionless) for a projectile of diameter
/// `d_cm`, with r_S/D evaluated at `v_km_s`:
///
/// ```text
/// F2* = 1                                                 for t_b/d ≥ (t_b/d)_crit
/// F2* = r_S/D − 2 (t_b/d)/(t_b/d)_crit (r_S/D − 1)
///             + ((t_b/d)/(t_b/d)_crit)² (r_S/D − 1)      for t_b/d < (t_b/d)_crit
///     = 1 + (r_S/D − 1) (1 − (t_b/d)/(t_b/d)_crit)²
/// ```
///
/// It runs from r_S/D with no bumper to 1 at the critical bumper, continuously and with
/// zero slope there.
pub fn f2_star(
    i: &EquationInputs,
    d_cm: f64,
    v_km_s: f64,
    formulation: Formulation,
    mass: ProjectileMass,
) -> f64 {
    f2_star_with_ratio(
        i,
        d_cm,
        v_km_s,
        mass,
        critical_bumper_ratio(i, d_cm, formulation),
    )
}

/// F2* for a given critical bumper ratio.
fn f2_star_with_ratio(
    i: &EquationInputs,
    d_cm: f64,
    v_km_s: f64,
    mass: ProjectileMass,
    critical_ratio: f64,
) -> f64 {
    let x = i.bumper_thickness_cm / d_cm / critical_ratio;
    if x >= 1.0 {
        1.0
    } else {
        1.0 + (shield_ratio(i, d_cm, v_km_s, mass) - 1.0) * (1.0 - x).powi(2)
    }
}

/// The hypervelocity critical diameter (cm) before de-rating, the F2* = 1 form of the
/// hypervelocity equation, at `v_km_s`:
///
/// ```text
/// D_0 = 3.918 t_w^(2/3) S^(1/3) (σ/70)^(1/3) / (ρ_p^(1/3) ρ_b^(1/9) (V cos θ)^(2/3))
/// ```
pub fn hypervelocity_base_diameter_cm(i: &EquationInputs, v_km_s: f64) -> f64 {
    HYPERVELOCITY_COEFFICIENT
        * i.rear_wall_thickness_cm.powf(2.0 / 3.0)
        * i.spacing_cm.cbrt()
        * (i.rear_wall_yield_ksi / HYPERVELOCITY_REFERENCE_YIELD_KSI).cbrt()
        / (i.projectile_density_g_cm3.cbrt()
            * i.bumper_density_g_cm3.powf(1.0 / 9.0)
            * (v_km_s * i.cos_angle).powf(2.0 / 3.0))
}

/// The hypervelocity critical diameter (cm) at `v_km_s`, the solution of the implicit
///
/// ```text
/// d_c = F2*(d_c)^(−2/3) D_0(V)
/// ```
///
/// with F2* taking r_S/D at `v_f2_km_s` (V_HV in Ryan & Christiansen 2011, V itself in the
/// modified formulation). Written as h(d) = d F2*(d)^(2/3) = D_0, and h increases with d
/// on each side of the S/d = 30 switch; d_c is the smallest diameter with h(d) ≥ D_0,
/// found by bisection. Where h jumps over D_0 at the switch of the original formulation
/// (no root: the equation has a diameter gap there), that is d_c = S/30.
pub fn hypervelocity_diameter_cm(
    i: &EquationInputs,
    v_km_s: f64,
    v_f2_km_s: f64,
    formulation: Formulation,
    mass: ProjectileMass,
) -> f64 {
    let target = hypervelocity_base_diameter_cm(i, v_km_s);
    let h = |d: f64, critical_ratio: f64| {
        d * f2_star_with_ratio(i, d, v_f2_km_s, mass, critical_ratio).powf(2.0 / 3.0)
    };
    match formulation {
        Formulation::RyanChristiansen2011 => {
            // S/d ≥ 30, i.e. d ≤ S/30, takes the far ratio; the switch itself is on that side.
            let switch = i.spacing_cm / SPACING_RATIO_FAR;
            if h(switch, CRITICAL_BUMPER_RATIO_FAR) >= target {
                smallest_reaching(|d| h(d, CRITICAL_BUMPER_RATIO_FAR), target, 0.0, switch)
            } else if h(switch, CRITICAL_BUMPER_RATIO_CLOSE) >= target {
                switch
            } else {
                let upper = bracket_above(|d| h(d, CRITICAL_BUMPER_RATIO_CLOSE), target, switch);
                smallest_reaching(|d| h(d, CRITICAL_BUMPER_RATIO_CLOSE), target, switch, upper)
            }
        }
        Formulation::RyanSchonberg2024 => {
            let ratio = |d: f64| critical_bumper_ratio(i, d, formulation);
            let upper = bracket_above(|d| h(d, ratio(d)), target, 0.0);
            smallest_reaching(|d| h(d, ratio(d)), target, 0.0, upper)
        }
    }
}

/// An upper bound above `lower` at which `h` reaches `target`: start at `max(target,
/// 2 lower)` and double. h(d) grows without bound (at least as d^(19/27)).
fn bracket_above(h: impl Fn(f64) -> f64, target: f64, lower: f64) -> f64 {
    let mut upper = target.max(2.0 * lower);
    for _ in 0..1100 {
        if h(upper) >= target || !upper.is_finite() {
            break;
        }
        upper *= 2.0;
    }
    upper
}

/// Bisection for the smallest d in (lo, hi] with h(d) ≥ target, given h(lo) < target ≤
/// h(hi) (lo itself need not be evaluated); returns the upper end of the final bracket.
fn smallest_reaching(h: impl Fn(f64) -> f64, target: f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if h(mid) >= target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Normal velocity (km/s) at which a projectile with bumper ratio `ratio` = t_b/d starts
/// to fragment on the bumper (Piekutowski, as used by Ryan & Christiansen 2011):
///
/// ```text
/// V_sh = 2.6 km/s                   for t_b/d ≥ 0.16
/// V_sh = 1.436 (t_b/d)^(−1/3) km/s  for t_b/d < 0.16
/// ```
pub fn shatter_onset_normal_velocity_km_s(ratio: f64) -> f64 {
    if ratio >= SHATTER_ONSET_RATIO {
        SHATTER_ONSET_CAP_KM_S
    } else {
        SHATTER_ONSET_COEFFICIENT_KM_S * ratio.powf(-1.0 / 3.0)
    }
}

/// Velocity (km/s) of the hypervelocity-regime boundary, V_HV = 7 / cos θ.
pub fn hypervelocity_transition_km_s(i: &EquationInputs) -> f64 {
    HYPERVELOCITY_NORMAL_VELOCITY_KM_S / i.cos_angle
}

/// Velocity (km/s) of the ballistic–shatter boundary V_LV.
///
/// [`ShatterOnset::Piekutowski`]: the velocity V_LV at which the projectile that just
/// perforates by the ballistic equation, d_LV = d_c,ballistic(V_LV), starts to fragment:
/// V_LV cos θ = V_sh(t_b/d_LV). With d_c,ballistic(V) = K V^(−12/19) this has a closed
/// form,
///
/// ```text
/// V*  = [1.436 (K/t_b)^(1/3) / cos θ]^(19/23)    (the thin-bumper law, if t_b/d_LV < 0.16)
/// V16 = (0.16 K / t_b)^(19/12)                    (where t_b/d_c,ballistic = 0.16)
/// V_LV = max(2.6 / cos θ, min(V*, V16))
/// ```
///
/// (V_LV = V16 where the onset law's step from 2.645 to 2.6 km/s at t_b/d = 0.16 falls
/// across the curve.) [`ShatterOnset::Capped`]: V_LV = 2.6 / cos θ. Either is limited to
/// V_HV, so that a shatter regime of zero width remains for extremely thin bumpers.
pub fn low_velocity_transition_km_s(i: &EquationInputs, onset: ShatterOnset) -> f64 {
    let capped = SHATTER_ONSET_CAP_KM_S / i.cos_angle;
    let v_lv = match onset {
        ShatterOnset::Capped => capped,
        ShatterOnset::Piekutowski => {
            let k = (ballistic_numerator(i) / ballistic_denominator(i)).powf(18.0 / 19.0);
            let tb = i.bumper_thickness_cm;
            let thin =
                (SHATTER_ONSET_COEFFICIENT_KM_S * (k / tb).cbrt() / i.cos_angle).powf(19.0 / 23.0);
            let at_ratio = (SHATTER_ONSET_RATIO * k / tb).powf(19.0 / 12.0);
            capped.max(thin.min(at_ratio))
        }
    };
    v_lv.min(hypervelocity_transition_km_s(i))
}
