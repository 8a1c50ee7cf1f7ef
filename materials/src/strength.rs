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
        }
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
