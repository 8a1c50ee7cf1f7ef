//! A material: density, elastic constants, EOS, strength, spall, ductile failure and
//! heating, and the per-point stress update both solvers call.
use serde::{Deserialize, Serialize};

use crate::tensor::{deviator, double_dot, largest_eigenvalue, spin_commutator, symmetric_part};
use crate::{Eos, EosState, RateMeasure, Strength, Sym3, VelocityGradient};

/// Spall / tensile failure model.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Spall {
    /// No spall: the tension is not limited and the point never fails by it.
    #[default]
    None,
    /// Pressure cut-off with LS-DYNA spall-type-2 semantics: once the pressure falls
    /// below `pressure` (negative, Pa) the point is failed for good: its tension and its
    /// deviatoric stress are zeroed from then on, compression is still carried.
    /// (Detection on the pressure, see [`Material::pressure`].) TOML:
    /// `spall = { type = "pressure_cutoff", pressure = -1.2e9 }`.
    PressureCutoff {
        /// Cut-off pressure (Pa), negative (tension).
        pressure: f64,
    },
    /// LS-DYNA's spall type 2 in full, detection included (`*MAT_JOHNSON_COOK`,
    /// `SPALL = 2`): the point fails for good once its largest principal stress
    /// `σ_max = −P + λ_max(S)` (tension positive) reaches `−pressure`; afterwards as
    /// [`Spall::PressureCutoff`]. Where the deviator pulls along the largest tension
    /// (uniaxial strain in tension, a stretched lip) it fails before the pressure alone
    /// reaches the cut-off. TOML: `spall = { type = "principal_stress", pressure = -1.2e9 }`.
    PrincipalStress {
        /// Cut-off pressure (Pa), negative: the point fails once σ_max ≥ −`pressure`.
        pressure: f64,
    },
    /// LS-DYNA's spall type 1 (`*MAT_JOHNSON_COOK`, `SPALL = 1`): the tensile pressure
    /// is limited, `P = max(P, pressure)` (`pressure` negative, Pa), and the point never
    /// fails by it: it keeps its deviatoric stress, and only a ductile [`Failure`] model
    /// lets it separate. TOML: `spall = { type = "pressure_limit", pressure = -1.2e9 }`.
    PressureLimit {
        /// Lowest pressure carried (Pa), negative (tension).
        pressure: f64,
    },
}

impl Spall {
    /// Whether an intact point at `pressure` (Pa, compression positive) with deviatoric
    /// stress `deviatoric` (Pa) spalls now.
    #[inline]
    fn detects(&self, pressure: f64, deviatoric: &Sym3) -> bool {
        match *self {
            Spall::None | Spall::PressureLimit { .. } => false,
            Spall::PressureCutoff { pressure: cutoff } => pressure < cutoff,
            Spall::PrincipalStress { pressure: cutoff } => {
                -pressure + largest_eigenvalue(deviatoric) >= -cutoff
            }
        }
    }
}

/// Ductile failure: a damage variable D accumulated from the plastic strain increments,
/// `D += Δε̄p / ε_f`; the point fails for good when D reaches 1, with the semantics of
/// [`Spall`] (deviatoric stress zero, no tension carried, compression still carried).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Failure {
    /// No ductile failure: the damage D stays 0.
    #[default]
    None,
    /// A constant failure strain, `ε_f = strain` (D = ε̄p/ε_f). TOML:
    /// `failure = { type = "plastic_strain", strain = 0.3 }`.
    PlasticStrain {
        /// Failure strain ε_f (–), the effective plastic strain at which D = 1.
        strain: f64,
    },
    /// Johnson & Cook (1985), "Fracture characteristics of three metals subjected to
    /// various strains, strain rates, temperatures and pressures", Eng. Fract. Mech. 21:
    ///
    /// `ε_f = [D1 + D2 exp(D3 σ*)] [1 + D4 ln ε̇*] [1 + D5 T*]`
    ///
    /// with the stress triaxiality `σ* = σ_m/σ_eq = −P/σ_eq`, **positive in tension**
    /// (Johnson & Cook's convention, so D3 is negative for metals), σ_eq the von Mises
    /// stress after the radial return, `ε̇* = max(ε̇/ε̇0, 1)` with ε̇ the equivalent
    /// strain rate that the Johnson–Cook strength uses, and T* the homologous
    /// temperature. TOML: `failure = { type = "johnson_cook", d1 = 0.13, d2 = 0.13,
    /// d3 = -1.5, d4 = 0.011, d5 = 0.0, reference_strain_rate = 1.0 }`.
    JohnsonCook {
        /// D1 (–), constant term of the triaxiality factor.
        d1: f64,
        /// D2 (–), amplitude of the exponential triaxiality term.
        d2: f64,
        /// D3 (–), triaxiality exponent coefficient (negative for metals).
        d3: f64,
        /// D4 (–), strain-rate coefficient.
        d4: f64,
        /// D5 (–), thermal coefficient.
        d5: f64,
        /// ε̇0 (1/s).
        reference_strain_rate: f64,
    },
}

impl Failure {
    /// Failure strain ε_f (–) at pressure `pressure` (Pa, compression positive), von
    /// Mises stress `von_mises` (Pa), equivalent strain rate (1/s) and homologous
    /// temperature T* (clamped to [0, 1]); `None` when the model never fails.
    pub fn failure_strain(
        &self,
        pressure: f64,
        von_mises: f64,
        equivalent_strain_rate: f64,
        homologous_temperature: f64,
    ) -> Option<f64> {
        match *self {
            Failure::None => None,
            Failure::PlasticStrain { strain } => Some(strain),
            Failure::JohnsonCook {
                d1,
                d2,
                d3,
                d4,
                d5,
                reference_strain_rate,
            } => {
                let triaxiality = if von_mises > 0.0 {
                    -pressure / von_mises
                } else {
                    0.0
                };
                // f64::max returns the non-NaN operand, so a NaN rate gives ε̇* = 1.
                let rate = (equivalent_strain_rate / reference_strain_rate).max(1.0);
                let t_star = homologous_temperature.clamp(0.0, 1.0);
                Some(
                    (d1 + d2 * (d3 * triaxiality).exp())
                        * (1.0 + d4 * rate.ln())
                        * (1.0 + d5 * t_star),
                )
            }
        }
    }
}

/// Where the temperature comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Heating {
    /// T = T0 + e/cp with e the specific internal energy (shock and plastic heating).
    #[default]
    InternalEnergy,
    /// T = T0 + (plastic work per unit mass)/cp (adiabatic heating from plastic work only).
    PlasticWork,
    /// The temperature of the equation of state with a constant specific heat:
    /// `T = T_s(ρ) + (e − e_s(ρ))/cp`, with e_s and T_s the energy and temperature of the
    /// isentrope through the reference state ([`Eos::reference_isentrope`]). Unlike
    /// [`Heating::InternalEnergy`] it does not count the recoverable energy of
    /// compression as heat: on the Al 2024-T3 Hugoniot at 29 GPa (Al on Al at 2.9 km/s),
    /// e = 1.05 MJ/kg gives T = 1 494 K (molten) that way and 694 K this way, of which
    /// 442 K is the isentrope's own rise. At the reference density the two agree.
    ThermalEnergy,
}

/// One material as read from a material library or a case file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Where the numbers come from (free text, carried into reports).
    #[serde(default)]
    pub source: String,
    /// Reference density ρ0 (kg/m³).
    pub density: f64,
    /// Shear modulus G (Pa).
    pub shear_modulus: f64,
    /// Young's modulus E (Pa); informative, used by verification references.
    #[serde(default)]
    pub youngs_modulus: Option<f64>,
    /// Poisson's ratio ν (–); informative, used by verification references.
    #[serde(default)]
    pub poissons_ratio: Option<f64>,
    /// Specific heat cp (J/(kg K)).
    pub specific_heat: f64,
    /// Reference (room) temperature T0 (K); the initial temperature.
    pub reference_temperature: f64,
    /// Melting temperature Tm (K); strength is zero at and above it. None: never melts.
    #[serde(default)]
    pub melt_temperature: Option<f64>,
    /// Equation of state, the pressure P(ρ, e).
    pub eos: Eos,
    /// Strength model, the deviatoric response.
    pub strength: Strength,
    /// Spall (tensile failure) model (none by default).
    #[serde(default)]
    pub spall: Spall,
    /// Ductile failure (none by default).
    #[serde(default)]
    pub failure: Failure,
    /// Where the temperature comes from ([`Heating::InternalEnergy`] by default).
    #[serde(default)]
    pub heating: Heating,
    /// Taylor–Quinney coefficient β (–): the fraction of the plastic work that becomes
    /// heat under [`Heating::PlasticWork`], `ΔT = β σy Δε̄p / (ρ cp)` (Taylor & Quinney
    /// 1934, "The latent energy remaining in a metal after cold working", Proc. R. Soc.
    /// A 143; 0.9 is the usual value for steels). 1 by default (all plastic work to heat).
    /// [`Heating::InternalEnergy`] and [`Heating::ThermalEnergy`] take the temperature
    /// from the internal energy, which holds all the plastic work; they accept only β = 1.
    #[serde(default = "full_conversion")]
    pub taylor_quinney: f64,
}

/// The default Taylor–Quinney coefficient: all plastic work to heat.
fn full_conversion() -> f64 {
    1.0
}

/// A material parameter that is out of its physical range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("`{key}`: {message}")]
pub struct MaterialError {
    /// Key path inside the material table, e.g. `eos.c`.
    pub key: String,
    /// What is wrong with the value, for the user.
    pub message: String,
}

/// Constitutive state carried by one material point (SPH particle or FE element).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StressPoint {
    /// Deviatoric Cauchy stress S (Pa).
    pub deviatoric: Sym3,
    /// Effective plastic strain ε̄p (–).
    pub plastic_strain: f64,
    /// Temperature T (K).
    pub temperature: f64,
    /// Ductile damage D (–, see [`Failure`]); 0 for a material without a failure model.
    #[serde(default)]
    pub damage: f64,
    /// Spalled (see [`Spall`]) or failed by damage (see [`Failure`]); permanent.
    pub failed: bool,
}

impl StressPoint {
    /// Stress-free, unstrained, unfailed point at temperature `temperature` (K).
    pub fn at_temperature(temperature: f64) -> Self {
        Self {
            deviatoric: [0.0; 6],
            plastic_strain: 0.0,
            temperature,
            damage: 0.0,
            failed: false,
        }
    }
}

/// `Err` with `key` and `message` unless `ok`.
fn check(ok: bool, key: &str, message: &str) -> Result<(), MaterialError> {
    if ok {
        Ok(())
    } else {
        Err(MaterialError {
            key: key.to_owned(),
            message: message.to_owned(),
        })
    }
}

/// `value` is finite and > 0.
fn positive(value: f64, key: &str, unit: &str) -> Result<(), MaterialError> {
    check(
        value.is_finite() && value > 0.0,
        key,
        &format!("must be a finite number > 0 ({unit}), got {value}"),
    )
}

/// `value` is finite and ≥ 0.
fn non_negative(value: f64, key: &str, unit: &str) -> Result<(), MaterialError> {
    check(
        value.is_finite() && value >= 0.0,
        key,
        &format!("must be a finite number ≥ 0 ({unit}), got {value}"),
    )
}

/// `value` is finite.
fn finite(value: f64, key: &str) -> Result<(), MaterialError> {
    check(
        value.is_finite(),
        key,
        &format!("must be a finite number, got {value}"),
    )
}

impl Material {
    /// Checks physical ranges. [`MaterialError::key`] is the dotted key inside the material
    /// table (`"density"`, `"eos.c"`, `"strength.a"`, `"spall.pressure"`, …). The first
    /// violation found is reported.
    ///
    /// Ranges: ρ0, cp, T0 > 0; G > 0 (≥ 0 for a hydrodynamic material); E > 0 and
    /// −1 < ν < 0.5 when given (not cross-checked against G: published sets, the paper's
    /// 6061-T6 included, are not exactly isotropic-consistent); Tm > T0 when given;
    /// Mie–Grüneisen C > 0, S1, γ0 ≥ 0, S2, S3, a finite; linear K > 0; Johnson–Cook
    /// A, B, C ≥ 0, n, m, ε̇0 > 0; elastic–perfectly plastic σy ≥ 0; spall cut-off < 0;
    /// failure strain > 0; Johnson–Cook damage D1, D2, D4 ≥ 0, D1 + D2 > 0, D3 finite,
    /// D5 > −1, ε̇0 > 0; Taylor–Quinney 0 ≤ β ≤ 1, and β = 1 unless the heating is
    /// `plastic_work`.
    pub fn validate(&self) -> Result<(), MaterialError> {
        positive(self.density, "density", "kg/m³")?;
        check(
            (0.0..=1.0).contains(&self.taylor_quinney),
            "taylor_quinney",
            &format!("must lie in [0, 1] (–), got {}", self.taylor_quinney),
        )?;
        check(
            self.taylor_quinney == 1.0 || self.heating == Heating::PlasticWork,
            "taylor_quinney",
            &format!(
                "{} needs heating = \"plastic_work\": the other heatings take the temperature from the internal energy, which holds all the plastic work",
                self.taylor_quinney
            ),
        )?;
        match self.strength {
            Strength::Hydrodynamic => non_negative(self.shear_modulus, "shear_modulus", "Pa")?,
            _ => positive(self.shear_modulus, "shear_modulus", "Pa")?,
        }
        if let Some(e) = self.youngs_modulus {
            positive(e, "youngs_modulus", "Pa")?;
        }
        if let Some(nu) = self.poissons_ratio {
            check(
                nu.is_finite() && nu > -1.0 && nu < 0.5,
                "poissons_ratio",
                &format!("must lie in (−1, 0.5), got {nu}"),
            )?;
        }
        positive(self.specific_heat, "specific_heat", "J/(kg K)")?;
        positive(self.reference_temperature, "reference_temperature", "K")?;
        if let Some(tm) = self.melt_temperature {
            check(
                tm.is_finite() && tm > self.reference_temperature,
                "melt_temperature",
                &format!(
                    "must be finite and above reference_temperature ({} K), got {tm}",
                    self.reference_temperature
                ),
            )?;
        }
        match &self.eos {
            Eos::MieGruneisen(mg) => {
                positive(mg.c, "eos.c", "m/s")?;
                non_negative(mg.s1, "eos.s1", "–")?;
                finite(mg.s2, "eos.s2")?;
                finite(mg.s3, "eos.s3")?;
                non_negative(mg.gamma0, "eos.gamma0", "–")?;
                finite(mg.a, "eos.a")?;
            }
            Eos::Linear { bulk_modulus } => positive(*bulk_modulus, "eos.bulk_modulus", "Pa")?,
        }
        match &self.strength {
            Strength::JohnsonCook(jc) => {
                non_negative(jc.a, "strength.a", "Pa")?;
                non_negative(jc.b, "strength.b", "Pa")?;
                positive(jc.n, "strength.n", "–")?;
                non_negative(jc.c, "strength.c", "–")?;
                positive(jc.m, "strength.m", "–")?;
                positive(
                    jc.reference_strain_rate,
                    "strength.reference_strain_rate",
                    "1/s",
                )?;
            }
            Strength::ElasticPerfectlyPlastic { yield_stress } => {
                non_negative(*yield_stress, "strength.yield_stress", "Pa")?;
            }
            Strength::Elastic | Strength::Hydrodynamic => {}
        }
        if let Spall::PressureCutoff { pressure }
        | Spall::PrincipalStress { pressure }
        | Spall::PressureLimit { pressure } = self.spall
        {
            check(
                pressure.is_finite() && pressure < 0.0,
                "spall.pressure",
                &format!("must be a finite negative pressure (tension, Pa), got {pressure}"),
            )?;
        }
        match self.failure {
            Failure::None => {}
            Failure::PlasticStrain { strain } => positive(strain, "failure.strain", "–")?,
            Failure::JohnsonCook {
                d1,
                d2,
                d3,
                d4,
                d5,
                reference_strain_rate,
            } => {
                non_negative(d1, "failure.d1", "–")?;
                non_negative(d2, "failure.d2", "–")?;
                check(
                    d1 + d2 > 0.0,
                    "failure.d2",
                    &format!("d1 + d2 must be > 0 (a failure strain), got {d1} + {d2}"),
                )?;
                finite(d3, "failure.d3")?;
                non_negative(d4, "failure.d4", "–")?;
                check(
                    d5.is_finite() && d5 > -1.0,
                    "failure.d5",
                    &format!("must be finite and > −1 (ε_f > 0 at melt), got {d5}"),
                )?;
                positive(
                    reference_strain_rate,
                    "failure.reference_strain_rate",
                    "1/s",
                )?;
            }
        }
        Ok(())
    }

    /// Stress-free state at the reference temperature T0: S = 0, ε̄p = 0, not failed.
    pub fn initial_point(&self) -> StressPoint {
        StressPoint::at_temperature(self.reference_temperature)
    }

    /// Homologous temperature T* = (T − T0)/(Tm − T0), clamped to ≥ 0 (–); 0 when the
    /// material has no melt temperature. T in K.
    #[inline]
    pub fn homologous_temperature(&self, temperature: f64) -> f64 {
        match self.melt_temperature {
            None => 0.0,
            Some(tm) => {
                let t0 = self.reference_temperature;
                // max() also maps NaN to 0.
                ((temperature - t0) / (tm - t0)).max(0.0)
            }
        }
    }

    /// EOS pressure (Pa) and bulk sound speed (m/s) at `density` (kg/m³) and
    /// `specific_internal_energy` (J/kg), see [`Eos::evaluate`], followed by spall.
    ///
    /// [`Spall::PressureCutoff`] applies LS-DYNA spall type 2 semantics, as docs/design.md
    /// (Physics) and the reference paper ask (LS-DYNA Keyword User's Manual Vol. II,
    /// `*MAT_JOHNSON_COOK` `SPALL`; Theory Manual, material 15): once spalled, the
    /// deviatoric stress is zero and no hydrostatic tension is carried, for all time. The
    /// *detection* is on the pressure (`P < cutoff`), which is what LS-DYNA's manual lists
    /// as `SPALL = 3`; its `SPALL = 2` detects on the maximum principal stress
    /// (σmax ≥ −cutoff) instead, which [`Spall::PrincipalStress`] does, with this `P` and
    /// the deviatoric stress the point holds when called (the last
    /// [`Material::update_deviatoric`]'s).
    ///
    /// * already failed (by spall or by [`Failure`]): `P = max(P, 0)` (compression
    ///   carried, no tension);
    /// * else if the spall model detects (`P < cutoff`, or `−P + λ_max(S) ≥ −cutoff`):
    ///   the point fails for good (`point.failed = true`), its deviatoric stress is
    ///   zeroed and `P = max(P, 0)`;
    /// * else [`Spall::PressureLimit`] limits the tension, `P = max(P, limit)`;
    /// * else `P` is returned as is (tension above the cut-off is carried).
    ///
    /// The sound speed is the EOS's, for the unclamped state. Call it before or after
    /// [`Material::update_deviatoric`] in the same step: a failed point keeps S = 0 either
    /// way.
    #[inline]
    pub fn pressure(
        &self,
        density: f64,
        specific_internal_energy: f64,
        point: &mut StressPoint,
    ) -> EosState {
        let mut state = self
            .eos
            .evaluate(self.density, density, specific_internal_energy);
        if !point.failed && self.spall.detects(state.pressure, &point.deviatoric) {
            point.failed = true;
            point.deviatoric = [0.0; 6];
        }
        state.pressure = self.limit_tension(state.pressure, point);
        state
    }

    /// The tension a point in state `point` carries, applied to an EOS pressure (Pa):
    /// `max(P, 0)` once failed, `max(P, limit)` under [`Spall::PressureLimit`], else `P`.
    /// It detects nothing: [`Material::pressure`] is where a point fails. Whoever
    /// predicts a pressure (the SPH energy equation's predictor) limits it with this, so
    /// that the stress work takes the pressure the forces will.
    #[inline]
    pub fn limit_tension(&self, pressure: f64, point: &StressPoint) -> f64 {
        if point.failed {
            pressure.max(0.0)
        } else if let Spall::PressureLimit { pressure: limit } = self.spall {
            pressure.max(limit)
        } else {
            pressure
        }
    }

    /// [`Heating::ThermalEnergy`]'s temperature (K) at `density` (kg/m³) and specific
    /// internal energy e (J/kg): `T = T0·(T_s/T0) + (e − e_s)/cp`.
    pub fn thermal_temperature(&self, density: f64, specific_internal_energy: f64) -> f64 {
        let (energy, ratio) = self.eos.reference_isentrope(self.density, density);
        self.reference_temperature * ratio
            + (specific_internal_energy - energy) / self.specific_heat
    }

    /// Longitudinal (dilatational) wave speed `√(c_bulk² + 4G/(3ρ))` (m/s) for the CFL
    /// limit, from the bulk speed (m/s) and the current density (kg/m³). G is used even
    /// for failed, molten or hydrodynamic points: conservative.
    #[inline]
    pub fn longitudinal_wave_speed(&self, bulk_sound_speed: f64, density: f64) -> f64 {
        (bulk_sound_speed * bulk_sound_speed + 4.0 * self.shear_modulus / (3.0 * density)).sqrt()
    }

    /// Advances the deviatoric stress of `point` over `dt` (s) with the velocity gradient
    /// `L[i][j] = ∂v_i/∂x_j` (1/s), at the current `density` (kg/m³) and
    /// `specific_internal_energy` e (J/kg). Returns the plastic work per unit mass of the
    /// step, `σy·Δε̄p/ρ` (J/kg, ≥ 0), which the caller may use for its energy accounting.
    ///
    /// 1. `D = sym L`, `W = skew L`, `D′ = dev D`.
    /// 2. Elastic trial stress with the Jaumann (co-rotational) rate `S^∇ = 2G D′`, i.e.
    ///    `Ṡ = 2G D′ + W S − S W`, integrated explicitly:
    ///    `S* = S + dt (2G D′ + W S − S W)` (then projected onto its deviator to remove
    ///    round-off drift in the trace).
    /// 3. Temperature: [`Heating::InternalEnergy`] sets `T = T0 + e/cp` (not clamped; T* is),
    ///    [`Heating::ThermalEnergy`] `T = T_s(ρ) + (e − e_s(ρ))/cp`;
    ///    [`Heating::PlasticWork`] keeps the carried T (raised in step 6).
    ///    `T* = (T − T0)/(Tm − T0) ≥ 0`.
    /// 4. Yield stress σy: Johnson–Cook `flow_stress(ε̄p, √(2/3 D′:D′), T*)` at the start-of-
    ///    step ε̄p (with [`RateMeasure::Plastic`] at the step's plastic rate Δε̄p/dt instead,
    ///    [`crate::JohnsonCook::plastic_rate_increment`]); elastic–perfectly plastic: constant; elastic: never yields (S = S*);
    ///    hydrodynamic: S = 0. Molten (T* ≥ 1, any strength) or failed (spall) points get
    ///    S = 0 and no plastic increment.
    /// 5. Radial return (Wilkins 1964, "Calculation of elastic-plastic flow", Methods in
    ///    Computational Physics 3): if `J2eq = √(3/2 S*:S*) > σy`, `S = S*·σy/J2eq` and
    ///    `Δε̄p = (J2eq − σy)/(3G)`; else `S = S*`.
    /// 6. [`Heating::PlasticWork`]: `T += β·σy·Δε̄p/(ρ cp)` (adiabatic, the
    ///    Taylor–Quinney fraction β of the plastic work to heat).
    /// 7. Damage ([`Failure`]): `D += Δε̄p/ε_f` with ε_f at `pressure` (Pa, the point's
    ///    last pressure, compression positive) and σ_eq = σy; at D ≥ 1 the point fails
    ///    for good and S = 0 (the plastic work of the step is still returned).
    ///
    /// Allocation-free; no iteration.
    #[inline]
    pub fn update_deviatoric(
        &self,
        point: &mut StressPoint,
        velocity_gradient: &VelocityGradient,
        dt: f64,
        density: f64,
        specific_internal_energy: f64,
        pressure: f64,
    ) -> f64 {
        match self.heating {
            Heating::InternalEnergy => {
                point.temperature =
                    self.reference_temperature + specific_internal_energy / self.specific_heat;
            }
            Heating::ThermalEnergy => {
                point.temperature = self.thermal_temperature(density, specific_internal_energy);
            }
            Heating::PlasticWork => {}
        }
        let t_star = self.homologous_temperature(point.temperature);
        if point.failed || matches!(self.strength, Strength::Hydrodynamic) || t_star >= 1.0 {
            point.deviatoric = [0.0; 6];
            return 0.0;
        }

        let d = symmetric_part(velocity_gradient);
        let d_dev = deviator(&d);
        let rot = spin_commutator(velocity_gradient, &point.deviatoric);
        let two_g = 2.0 * self.shear_modulus;
        let s = &point.deviatoric;
        let mut trial: Sym3 = [0.0; 6];
        for i in 0..6 {
            trial[i] = s[i] + dt * (two_g * d_dev[i] + rot[i]);
        }
        let trial = deviator(&trial);

        let j2eq = (1.5 * double_dot(&trial, &trial)).sqrt();
        let mut rate = (2.0 / 3.0 * double_dot(&d_dev, &d_dev)).sqrt();
        let yield_stress = match &self.strength {
            Strength::JohnsonCook(jc) if jc.rate == RateMeasure::Plastic => {
                let increment = jc.plastic_rate_increment(
                    j2eq,
                    self.shear_modulus,
                    dt,
                    point.plastic_strain,
                    t_star,
                );
                rate = increment / dt;
                jc.flow_stress(point.plastic_strain, rate, t_star)
            }
            Strength::JohnsonCook(jc) => jc.flow_stress(point.plastic_strain, rate, t_star),
            Strength::ElasticPerfectlyPlastic { yield_stress } => *yield_stress,
            Strength::Elastic => f64::INFINITY,
            Strength::Hydrodynamic => 0.0, // handled above
        };

        if j2eq > yield_stress {
            let scale = yield_stress / j2eq;
            for (si, ti) in point.deviatoric.iter_mut().zip(trial) {
                *si = ti * scale;
            }
            let d_eps = (j2eq - yield_stress) / (3.0 * self.shear_modulus);
            point.plastic_strain += d_eps;
            let work = yield_stress * d_eps / density;
            if self.heating == Heating::PlasticWork {
                point.temperature += self.taylor_quinney * work / self.specific_heat;
            }
            if let Some(strain) = self
                .failure
                .failure_strain(pressure, yield_stress, rate, t_star)
            {
                point.damage += d_eps / strain;
                if point.damage >= 1.0 {
                    point.failed = true;
                    point.deviatoric = [0.0; 6];
                }
            }
            work
        } else {
            point.deviatoric = trial;
            0.0
        }
    }
}
