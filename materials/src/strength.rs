//! Strength models.
use serde::{Deserialize, Serialize};

/// Johnson–Cook flow stress parameters (Johnson & Cook 1983):
/// σy = (A + B ε̄pⁿ)(1 + C ln ε̇*)(1 − T*ᵐ), ε̇* = max(ε̇/ε̇0, 1), T* = (T − T0)/(Tm − T0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JohnsonCook {
    /// Initial yield stress A (Pa).
    pub a: f64,
    /// Hardening modulus B (Pa).
    pub b: f64,
    /// Hardening exponent n (–).
    pub n: f64,
    /// Strain-rate coefficient C (–).
    pub c: f64,
    /// Thermal-softening exponent m (–).
    pub m: f64,
    /// Reference strain rate ε̇0 (1/s).
    #[serde(default = "unit_rate")]
    pub reference_strain_rate: f64,
    /// Which strain rate ε̇ the rate factor takes ([`RateMeasure::Total`] by default).
    #[serde(default)]
    pub rate: RateMeasure,
}

/// The strain rate of the Johnson–Cook rate factor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RateMeasure {
    /// The total deviatoric strain rate `√(2/3 D′:D′)` of the step (elastic and plastic).
    #[default]
    Total,
    /// The plastic strain rate `Δε̄p/Δt` of the step, solved with the radial return
    /// (Abaqus's and LS-DYNA's reading of Johnson & Cook); see
    /// [`JohnsonCook::plastic_rate_increment`].
    Plastic,
}

fn unit_rate() -> f64 {
    1.0
}

/// Deviatoric response, chosen per material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Strength {
    /// Johnson–Cook flow stress with J2 radial return (see [`JohnsonCook::flow_stress`]).
    JohnsonCook(JohnsonCook),
    /// Constant yield stress (Pa).
    ElasticPerfectlyPlastic {
        /// Yield stress σy (Pa).
        yield_stress: f64,
    },
    /// Linear elastic deviatoric response, never yields.
    Elastic,
    /// No deviatoric stress (fluid).
    Hydrodynamic,
}

impl JohnsonCook {
    /// Johnson–Cook flow stress (Pa), Johnson & Cook (1983), "A constitutive model and
    /// data for metals subjected to large strains, high strain rates and high
    /// temperatures", Proc. 7th Int. Symp. on Ballistics, The Hague, pp. 541–547:
    ///
    /// ```text
    /// σy = (A + B ε̄pⁿ)(1 + C ln ε̇*)(1 − T*ᵐ),   ε̇* = max(ε̇/ε̇0, 1)
    /// ```
    ///
    /// * `plastic_strain` ε̄p (–), taken as 0 if negative;
    /// * `equivalent_strain_rate` ε̇ (1/s), `√(2/3 D′:D′)`; rates below ε̇0 give ε̇* = 1, so
    ///   the rate factor never drops below 1 (LS-DYNA `*MAT_015` does the same);
    /// * `homologous_temperature` T* = (T − T0)/(Tm − T0), given already clamped to ≥ 0
    ///   (a negative value is treated as 0). Returns 0 for T* ≥ 1 (melt).
    #[inline]
    pub fn flow_stress(
        &self,
        plastic_strain: f64,
        equivalent_strain_rate: f64,
        homologous_temperature: f64,
    ) -> f64 {
        let t_star = homologous_temperature.max(0.0);
        if t_star >= 1.0 {
            return 0.0;
        }
        let eps = plastic_strain.max(0.0);
        let hardening = if eps > 0.0 {
            self.a + self.b * eps.powf(self.n)
        } else {
            self.a
        };
        // f64::max returns the non-NaN operand, so a NaN rate gives ε̇* = 1.
        let rate_ratio = (equivalent_strain_rate / self.reference_strain_rate).max(1.0);
        let rate = 1.0 + self.c * rate_ratio.ln();
        let thermal = if t_star > 0.0 {
            1.0 - t_star.powf(self.m)
        } else {
            1.0
        };
        hardening * rate * thermal
    }

    /// The plastic increment Δε̄p (–) of a radial return whose yield stress takes the
    /// plastic strain rate Δε̄p/Δt ([`RateMeasure::Plastic`]): the root of
    ///
    /// ```text
    /// f(Δ) = J2eq − 3G Δ − σ0 (1 + C ln max(Δ/(Δt ε̇0), 1)) = 0,   σ0 = (A + B ε̄pⁿ)(1 − T*ᵐ)
    /// ```
    ///
    /// with J2eq the von Mises stress of the elastic trial (Pa), G the shear modulus (Pa),
    /// `dt` the step (s), ε̄p the start-of-step plastic strain (explicit hardening, as
    /// the total-rate return). f decreases and is convex in Δ: below `Δt ε̇0` the factor
    /// is 1 and the root is `(J2eq − σ0)/(3G)`; above it Newton's iteration from
    /// `Δt ε̇0` climbs to the root from the left without overshoot. 0 when J2eq ≤ σ0.
    pub fn plastic_rate_increment(
        &self,
        trial_von_mises: f64,
        shear_modulus: f64,
        dt: f64,
        plastic_strain: f64,
        homologous_temperature: f64,
    ) -> f64 {
        let static_yield = self.flow_stress(plastic_strain, 0.0, homologous_temperature);
        let three_g = 3.0 * shear_modulus;
        let f = |increment: f64| {
            trial_von_mises
                - three_g * increment
                - static_yield
                    * (1.0
                        + self.c
                            * (increment / (dt * self.reference_strain_rate))
                                .max(1.0)
                                .ln())
        };
        let threshold = dt * self.reference_strain_rate;
        if trial_von_mises <= static_yield {
            return 0.0;
        }
        if f(threshold) <= 0.0 || self.c == 0.0 {
            return (trial_von_mises - static_yield) / three_g;
        }
        let mut increment = threshold;
        for _ in 0..50 {
            let slope = -three_g - static_yield * self.c / increment;
            let next = increment - f(increment) / slope;
            if next - increment <= 1e-15 * next {
                return next;
            }
            increment = next;
        }
        increment
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn al6061() -> JohnsonCook {
        JohnsonCook {
            a: 324.1e6,
            b: 113.8e6,
            n: 0.42,
            c: 0.002,
            m: 1.34,
            reference_strain_rate: 1.0,
            rate: RateMeasure::Total,
        }
    }

    /// The plastic-rate return lands on the surface of its own rate: after the
    /// increment Δ the stress J2eq − 3GΔ equals σy at ε̇ = Δ/Δt.
    #[test]
    fn the_plastic_rate_return_is_consistent_with_its_rate() {
        let jc = JohnsonCook {
            c: 0.025,
            ..al6061()
        };
        let (g, dt) = (27.6e9, 1e-8);
        for trial in [380e6, 400e6, 900e6, 3e9] {
            let d = jc.plastic_rate_increment(trial, g, dt, 0.2, 0.1);
            let stress = trial - 3.0 * g * d;
            let yield_at_rate = jc.flow_stress(0.2, d / dt, 0.1);
            assert!(d > 0.0, "{trial}: {d}");
            assert!(
                (stress - yield_at_rate).abs() <= 1e-9 * yield_at_rate,
                "{trial}: {stress} vs {yield_at_rate}"
            );
        }
        assert_eq!(jc.plastic_rate_increment(100e6, g, dt, 0.2, 0.1), 0.0);
    }

    #[test]
    fn quasi_static_room_temperature_is_a_plus_hardening() {
        let jc = al6061();
        assert_eq!(jc.flow_stress(0.0, 0.0, 0.0), 324.1e6);
        assert_eq!(jc.flow_stress(-1.0, 0.5, -0.2), 324.1e6);
        assert_relative_eq!(
            jc.flow_stress(0.1, 1.0, 0.0),
            324.1e6 + 113.8e6 * 0.1f64.powf(0.42),
            max_relative = 1e-15
        );
    }

    #[test]
    fn rate_and_temperature_factors() {
        let jc = al6061();
        // 1e4 /s: factor 1 + 0.002 ln 1e4.
        assert_relative_eq!(
            jc.flow_stress(0.0, 1e4, 0.0),
            324.1e6 * (1.0 + 0.002 * 1e4f64.ln()),
            max_relative = 1e-15
        );
        assert_relative_eq!(
            jc.flow_stress(0.0, 1.0, 0.5),
            324.1e6 * (1.0 - 0.5f64.powf(1.34)),
            max_relative = 1e-15
        );
        assert_eq!(jc.flow_stress(0.3, 1e6, 1.0), 0.0);
        assert_eq!(jc.flow_stress(0.3, 1e6, 2.5), 0.0);
        // A non-unit reference rate shifts the rate factor.
        let slow = JohnsonCook {
            reference_strain_rate: 1e-3,
            ..al6061()
        };
        assert_relative_eq!(
            slow.flow_stress(0.0, 1.0, 0.0),
            324.1e6 * (1.0 + 0.002 * 1e3f64.ln()),
            max_relative = 1e-15
        );
    }

    #[test]
    fn strength_serde_shape() {
        let s: Strength = toml::from_str(
            "type = \"johnson_cook\"\na = 1.0\nb = 2.0\nn = 0.5\nc = 0.01\nm = 1.0\n",
        )
        .unwrap();
        match s {
            Strength::JohnsonCook(jc) => assert_eq!(jc.reference_strain_rate, 1.0),
            other => panic!("{other:?}"),
        }
        let s: Strength = toml::from_str("type = \"hydrodynamic\"").unwrap();
        assert_eq!(s, Strength::Hydrodynamic);
    }
}
