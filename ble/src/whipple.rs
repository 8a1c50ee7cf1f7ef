//! The JSC Whipple BLE with SI units at the API: shield and projectile in, critical
//! diameter (m) and verdict out. The equations and their sources are in the
//! [crate documentation](crate); [`crate::equations`] holds them in their own units.

use serde::{Deserialize, Serialize};

use crate::equations::{self, EquationInputs, OBLIQUITY_LIMIT_DEG, PA_PER_KSI};

/// Centimetres per metre.
const CM_PER_M: f64 = 100.0;
/// (kg/m³) per (g/cm³).
const KG_M3_PER_G_CM3: f64 = 1.0e3;
/// (m/s) per (km/s).
const M_S_PER_KM_S: f64 = 1.0e3;

/// A Whipple shield: a bumper, a gap, a rear wall. SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WhippleShield {
    /// Bumper thickness t_b (m).
    pub bumper_thickness_m: f64,
    /// Bumper density ρ_b (kg/m³).
    pub bumper_density_kg_m3: f64,
    /// Rear-wall thickness t_w (m).
    pub rear_wall_thickness_m: f64,
    /// Rear-wall density (kg/m³). Checked but not used: the JSC Whipple equation has no
    /// rear-wall density (the modified NNO equation and others do).
    pub rear_wall_density_kg_m3: f64,
    /// Rear-wall yield stress σ (Pa). The equation takes ksi; converted inside with
    /// [`PA_PER_KSI`] (1 ksi = 6.894 757 MPa).
    pub rear_wall_yield_stress_pa: f64,
    /// Spacing S between bumper and rear wall (m), the gap the debris cloud crosses (for
    /// the Airbus shield 60 mm, bumper rear face to rear-wall front face).
    pub spacing_m: f64,
}

/// A spherical projectile, without its diameter (which is the unknown of the BLE). SI
/// units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Projectile {
    /// Projectile density ρ_p (kg/m³).
    pub density_kg_m3: f64,
    /// Impact speed V (m/s).
    pub velocity_m_s: f64,
    /// Impact angle θ from the shield normal (rad), 0 ≤ θ ≤ π/2. Angles above the
    /// obliquity limit of 65° are evaluated at 65°.
    pub impact_angle_rad: f64,
}

/// The velocity regime of the JSC Whipple BLE an impact falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Regime {
    /// V ≤ V_LV: the projectile stays intact and the ballistic equation holds.
    Ballistic,
    /// V_LV < V < V_HV: the projectile fragments; d_c is interpolated linearly in V.
    Shatter,
    /// V ≥ V_HV: the projectile melts or vaporises; the hypervelocity equation holds.
    Hypervelocity,
}

/// Which statement of the JSC Whipple BLE to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    /// Ryan & Christiansen (2011): (t_b/d)_crit = 0.25 (S/d < 30) or 0.20 (S/d ≥ 30), and
    /// F2*'s r_S/D evaluated at V_HV.
    #[default]
    RyanChristiansen2011,
    /// The modified JSC Whipple BLE of pyBLOSSUM's `BLE_JSCwhipple_mod.py` (Ryan &
    /// Schonberg 2024): (t_b/d)_crit interpolated linearly between S/d = 15 and 30 and
    /// scaled by ρ_p/ρ_b, and r_S/D at the impact velocity in the hypervelocity regime
    /// (Squire et al., NASA/TM-2015-218780).
    RyanSchonberg2024,
}

/// The projectile mass in the NNO rear-wall thickness inside r_S/D.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProjectileMass {
    /// m = π d³ ρ_p / 6, the mass of the sphere, which the constant 3.918 of the same NNO
    /// equation assumes.
    #[default]
    Sphere,
    /// m = π (d/2)³ ρ_p = π d³ ρ_p / 8, as pyBLOSSUM computes it (the 4/3 is missing).
    PyBlossum,
}

/// How the ballistic–shatter boundary V_LV is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShatterOnset {
    /// V_LV cos θ is the fragmentation onset of the projectile that just perforates there
    /// by the ballistic equation: 2.6 km/s, or 1.436 (t_b/d)^(−1/3) km/s for t_b/d < 0.16.
    #[default]
    Piekutowski,
    /// V_LV = 2.6 km/s / cos θ whatever t_b/d, which is what pyBLOSSUM's transition solve
    /// returns.
    Capped,
}

/// The JSC Whipple ballistic-limit equation with its options.
///
/// [`JscWhipple::default()`] is the equation as Ryan & Christiansen (2011) give it;
/// [`JscWhipple::pyblossum`] reproduces pyBLOSSUM's implementations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct JscWhipple {
    /// Original or modified statement.
    pub formulation: Formulation,
    /// Projectile mass inside r_S/D.
    pub projectile_mass: ProjectileMass,
    /// Ballistic–shatter boundary.
    pub shatter_onset: ShatterOnset,
}

/// The regime boundaries of an impact configuration (they depend on the shield, the
/// projectile density and the angle, not on the speed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transitions {
    /// V_LV (m/s): the ballistic regime is V ≤ V_LV.
    pub low_velocity_m_s: f64,
    /// V_HV = 7 km/s / cos θ_e (m/s): the hypervelocity regime is V ≥ V_HV.
    pub hypervelocity_m_s: f64,
    /// θ_e = min(θ, 65°) (rad), the angle the equation is evaluated at.
    pub effective_angle_rad: f64,
}

/// The ballistic limit of one impact configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallisticLimit {
    /// Critical projectile diameter d_c (m): projectiles with d ≥ d_c perforate the rear
    /// wall (or detach spall from it).
    pub critical_diameter_m: f64,
    /// Regime of the impact speed.
    pub regime: Regime,
    /// Regime boundaries.
    pub transitions: Transitions,
}

/// An input outside the range the equation is defined for.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BleError {
    /// A quantity is not finite or outside its range.
    #[error("{quantity} = {value} is invalid: it must be {requirement}")]
    InvalidInput {
        /// Name of the quantity, with its unit.
        quantity: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
}

/// Checks that `value` is finite and positive.
fn positive(quantity: &'static str, value: f64) -> Result<f64, BleError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(BleError::InvalidInput {
            quantity,
            value,
            requirement: "finite and > 0",
        })
    }
}

impl WhippleShield {
    /// Checks every field: finite and positive.
    pub fn validate(&self) -> Result<(), BleError> {
        positive("bumper_thickness_m", self.bumper_thickness_m)?;
        positive("bumper_density_kg_m3", self.bumper_density_kg_m3)?;
        positive("rear_wall_thickness_m", self.rear_wall_thickness_m)?;
        positive("rear_wall_density_kg_m3", self.rear_wall_density_kg_m3)?;
        positive("rear_wall_yield_stress_pa", self.rear_wall_yield_stress_pa)?;
        positive("spacing_m", self.spacing_m)?;
        Ok(())
    }
}

impl Projectile {
    /// Checks the density and speed (finite, positive) and the angle (0 ≤ θ ≤ π/2).
    pub fn validate(&self) -> Result<(), BleError> {
        positive("projectile density_kg_m3", self.density_kg_m3)?;
        positive("projectile velocity_m_s", self.velocity_m_s)?;
        check_angle(self.impact_angle_rad)
    }
}

/// Checks 0 ≤ θ ≤ π/2.
fn check_angle(angle: f64) -> Result<(), BleError> {
    if (0.0..=std::f64::consts::FRAC_PI_2).contains(&angle) {
        Ok(())
    } else {
        Err(BleError::InvalidInput {
            quantity: "projectile impact_angle_rad",
            value: angle,
            requirement: "between 0 and π/2",
        })
    }
}

/// θ_e = min(θ, 65°) (rad).
pub fn effective_angle_rad(impact_angle_rad: f64) -> f64 {
    impact_angle_rad.min(OBLIQUITY_LIMIT_DEG.to_radians())
}

/// The equation inputs (cm, g/cm³, ksi) of a shield and a projectile density and angle.
fn equation_inputs(
    shield: &WhippleShield,
    projectile_density_kg_m3: f64,
    impact_angle_rad: f64,
) -> EquationInputs {
    EquationInputs {
        bumper_thickness_cm: shield.bumper_thickness_m * CM_PER_M,
        bumper_density_g_cm3: shield.bumper_density_kg_m3 / KG_M3_PER_G_CM3,
        rear_wall_thickness_cm: shield.rear_wall_thickness_m * CM_PER_M,
        rear_wall_yield_ksi: shield.rear_wall_yield_stress_pa / PA_PER_KSI,
        spacing_cm: shield.spacing_m * CM_PER_M,
        projectile_density_g_cm3: projectile_density_kg_m3 / KG_M3_PER_G_CM3,
        cos_angle: effective_angle_rad(impact_angle_rad).cos(),
    }
}

impl JscWhipple {
    /// The equation as Ryan & Christiansen (2011) give it (the default).
    pub const RYAN_CHRISTIANSEN_2011: JscWhipple = JscWhipple {
        formulation: Formulation::RyanChristiansen2011,
        projectile_mass: ProjectileMass::Sphere,
        shatter_onset: ShatterOnset::Piekutowski,
    };

    /// The modified equation (Ryan & Schonberg 2024), with the sphere mass and the
    /// Piekutowski onset.
    pub const RYAN_SCHONBERG_2024: JscWhipple = JscWhipple {
        formulation: Formulation::RyanSchonberg2024,
        projectile_mass: ProjectileMass::Sphere,
        shatter_onset: ShatterOnset::Piekutowski,
    };

    /// pyBLOSSUM's implementation of `formulation` (`BLE_JSCwhipple.py` or
    /// `BLE_JSCwhipple_mod.py`): its projectile mass π(d/2)³ρ_p and its 2.6 km/s / cos θ
    /// transition. For comparison with its curves only.
    pub const fn pyblossum(formulation: Formulation) -> JscWhipple {
        JscWhipple {
            formulation,
            projectile_mass: ProjectileMass::PyBlossum,
            shatter_onset: ShatterOnset::Capped,
        }
    }

    /// The regime boundaries V_LV and V_HV for a shield, a projectile density (kg/m³) and
    /// an impact angle (rad).
    pub fn transitions(
        &self,
        shield: &WhippleShield,
        projectile_density_kg_m3: f64,
        impact_angle_rad: f64,
    ) -> Result<Transitions, BleError> {
        shield.validate()?;
        positive("projectile density_kg_m3", projectile_density_kg_m3)?;
        check_angle(impact_angle_rad)?;
        let inputs = equation_inputs(shield, projectile_density_kg_m3, impact_angle_rad);
        let (v_lv, v_hv) = self.transitions_km_s(&inputs);
        Ok(Transitions {
            low_velocity_m_s: v_lv * M_S_PER_KM_S,
            hypervelocity_m_s: v_hv * M_S_PER_KM_S,
            effective_angle_rad: effective_angle_rad(impact_angle_rad),
        })
    }

    /// V_LV and V_HV (km/s) from checked equation inputs.
    fn transitions_km_s(&self, inputs: &EquationInputs) -> (f64, f64) {
        (
            equations::low_velocity_transition_km_s(inputs, self.shatter_onset),
            equations::hypervelocity_transition_km_s(inputs),
        )
    }

    /// The hypervelocity critical diameter (cm) at `v_km_s`, with r_S/D at V_HV or V by
    /// the formulation.
    fn hypervelocity_cm(&self, inputs: &EquationInputs, v_km_s: f64, v_hv_km_s: f64) -> f64 {
        let v_f2 = match self.formulation {
            Formulation::RyanChristiansen2011 => v_hv_km_s,
            Formulation::RyanSchonberg2024 => v_km_s,
        };
        equations::hypervelocity_diameter_cm(
            inputs,
            v_km_s,
            v_f2,
            self.formulation,
            self.projectile_mass,
        )
    }

    /// The ballistic limit of a shield and a projectile: critical diameter, regime and
    /// regime boundaries.
    pub fn evaluate(
        &self,
        shield: &WhippleShield,
        projectile: &Projectile,
    ) -> Result<BallisticLimit, BleError> {
        shield.validate()?;
        projectile.validate()?;
        let inputs = equation_inputs(
            shield,
            projectile.density_kg_m3,
            projectile.impact_angle_rad,
        );
        let (v_lv, v_hv) = self.transitions_km_s(&inputs);
        let v = projectile.velocity_m_s / M_S_PER_KM_S;
        let (regime, d_cm) = if v <= v_lv {
            (
                Regime::Ballistic,
                equations::ballistic_diameter_cm(&inputs, v),
            )
        } else if v >= v_hv {
            (
                Regime::Hypervelocity,
                self.hypervelocity_cm(&inputs, v, v_hv),
            )
        } else {
            let low = equations::ballistic_diameter_cm(&inputs, v_lv);
            let high = self.hypervelocity_cm(&inputs, v_hv, v_hv);
            (
                Regime::Shatter,
                low + (high - low) * (v - v_lv) / (v_hv - v_lv),
            )
        };
        Ok(BallisticLimit {
            critical_diameter_m: d_cm / CM_PER_M,
            regime,
            transitions: Transitions {
                low_velocity_m_s: v_lv * M_S_PER_KM_S,
                hypervelocity_m_s: v_hv * M_S_PER_KM_S,
                effective_angle_rad: effective_angle_rad(projectile.impact_angle_rad),
            },
        })
    }

    /// Critical projectile diameter d_c (m).
    pub fn critical_diameter_m(
        &self,
        shield: &WhippleShield,
        projectile: &Projectile,
    ) -> Result<f64, BleError> {
        Ok(self.evaluate(shield, projectile)?.critical_diameter_m)
    }

    /// The verdict: does a projectile of diameter `diameter_m` (m) perforate the rear wall,
    /// d ≥ d_c?
    pub fn perforates(
        &self,
        shield: &WhippleShield,
        projectile: &Projectile,
        diameter_m: f64,
    ) -> Result<bool, BleError> {
        positive("projectile diameter_m", diameter_m)?;
        Ok(diameter_m >= self.critical_diameter_m(shield, projectile)?)
    }
}

/// Critical projectile diameter d_c (m) by the JSC Whipple BLE as Ryan & Christiansen
/// (2011) give it ([`JscWhipple::default()`]).
pub fn critical_diameter(shield: &WhippleShield, projectile: &Projectile) -> Result<f64, BleError> {
    JscWhipple::default().critical_diameter_m(shield, projectile)
}

/// Does a projectile of diameter `diameter_m` (m) perforate the rear wall, d ≥ d_c, by the
/// JSC Whipple BLE as Ryan & Christiansen (2011) give it?
pub fn perforates(
    shield: &WhippleShield,
    projectile: &Projectile,
    diameter_m: f64,
) -> Result<bool, BleError> {
    JscWhipple::default().perforates(shield, projectile, diameter_m)
}
