//! Equations of state.
use serde::{Deserialize, Serialize};

/// Mie–Grüneisen parameters (LS-DYNA `*EOS_GRUNEISEN`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MieGruneisen {
    /// Bulk sound speed C (m/s), intercept of the Us–up Hugoniot.
    pub c: f64,
    /// Us–up slope coefficients S1, S2, S3 (–).
    pub s1: f64,
    /// Second Us–up coefficient S2 (–), of the term S2μ²/(μ + 1) in the compression
    /// denominator; 0 by default (a linear Us–up fit).
    #[serde(default)]
    pub s2: f64,
    /// Third Us–up coefficient S3 (–), of the term S3μ³/(μ + 1)² in the compression
    /// denominator; 0 by default.
    #[serde(default)]
    pub s3: f64,
    /// Grüneisen gamma γ0 (–).
    pub gamma0: f64,
    /// First-order volume correction a to γ0 (–).
    #[serde(default)]
    pub a: f64,
}

impl MieGruneisen {
    /// The compression branch's reference curve p_ref(μ) = ρ0C²μ[1 + (1 − γ0/2)μ −
    /// (a/2)μ²] / D(μ)² and its μ-derivative, `k` = ρ0C², with D clamped at
    /// [`MIN_DENOMINATOR`].
    #[inline]
    fn compression_curve(&self, k: f64, mu: f64) -> (f64, f64) {
        let mu1 = 1.0 + mu;
        let mut den = 1.0
            - (self.s1 - 1.0) * mu
            - self.s2 * mu * mu / mu1
            - self.s3 * mu * mu * mu / (mu1 * mu1);
        let mut dden = -(self.s1 - 1.0)
            - self.s2 * (mu * mu + 2.0 * mu) / (mu1 * mu1)
            - self.s3 * (mu * mu * mu + 3.0 * mu * mu) / (mu1 * mu1 * mu1);
        if den < MIN_DENOMINATOR || den.is_nan() {
            den = MIN_DENOMINATOR;
            dden = 0.0;
        }
        let num = 1.0 + (1.0 - 0.5 * self.gamma0) * mu - 0.5 * self.a * mu * mu;
        let dnum = (1.0 - 0.5 * self.gamma0) - self.a * mu;
        let den2 = den * den;
        let p = k * mu * num / den2;
        let dp = k * ((num + mu * dnum) / den2 - 2.0 * mu * num * dden / (den2 * den));
        (p, dp)
    }

    /// The reference curve `p_ref(μ)` as [`Eos::evaluate`] uses it, and its μ-derivative:
    /// LS-DYNA's in compression up to the curve's peak, the ambient bulk modulus beyond
    /// it and in expansion.
    #[inline]
    fn reference_pressure(&self, k: f64, mu: f64) -> (f64, f64) {
        if mu > 0.0 {
            let (p, dp) = self.compression_curve(k, mu);
            if dp >= 0.0 {
                (p, dp)
            } else {
                let peak = self.compression_peak(k, mu);
                (self.compression_curve(k, peak).0 + k * (mu - peak), k)
            }
        } else {
            (k * mu, k)
        }
    }

    /// `ln(T_s/T0)` on the isentrope through the reference state, `∫₀^μ (γ0 + aμ′)/(1 +
    /// μ′)² dμ′ = γ0 μ/(1 + μ) + a[ln(1 + μ) + 1/(1 + μ) − 1]` (see
    /// [`Eos::reference_isentrope`]).
    #[inline]
    fn isentrope_log_temperature_ratio(&self, mu: f64) -> f64 {
        let mu1 = 1.0 + mu;
        self.gamma0 * mu / mu1 + self.a * (mu1.ln() + 1.0 / mu1 - 1.0)
    }

    /// The compression in (0, `mu`] at which the reference curve stops rising, for a `mu`
    /// where it falls (bisection on the sign of its slope, which is ρ0C² > 0 at μ = 0).
    fn compression_peak(&self, k: f64, mu: f64) -> f64 {
        let (mut rising, mut falling) = (0.0, mu);
        for _ in 0..60 {
            let mid = 0.5 * (rising + falling);
            if self.compression_curve(k, mid).1 >= 0.0 {
                rising = mid;
            } else {
                falling = mid;
            }
        }
        rising
    }
}

/// Equation of state, chosen per material in the material library.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Eos {
    /// Mie–Grüneisen EOS with a Us–up Hugoniot as reference (LS-DYNA `*EOS_GRUNEISEN`, see
    /// [`Eos::evaluate`]). TOML: `eos = { type = "mie_gruneisen", c = …, s1 = …, gamma0 = … }`.
    MieGruneisen(MieGruneisen),
    /// P = K μ (small-strain elastic verification problems).
    Linear {
        /// Bulk modulus K (Pa).
        bulk_modulus: f64,
    },
}

/// Result of an EOS evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EosState {
    /// Pressure (Pa), compression positive.
    pub pressure: f64,
    /// Adiabatic bulk sound speed (m/s), floored at a small positive fraction of the reference speed.
    pub sound_speed: f64,
}

/// Smallest value the Mie–Grüneisen compression denominator is allowed to take. The
/// denominator `1 − (S1 − 1)μ − …` reaches zero at the compression limit of the linear
/// Us–up fit (μ = 1/(S1 − 1), 2.5 for S1 = 1.4); clamping it keeps the pressure huge but
/// finite instead of infinite, negative or NaN beyond that point.
const MIN_DENOMINATOR: f64 = 1e-3;

/// Lower bound of the returned sound speed as a fraction of the reference bulk speed, so
/// the CFL limit never sees zero, a negative c² or NaN (e.g. in strong expansion, where
/// the Mie–Grüneisen tangent can go negative).
const SOUND_SPEED_FLOOR: f64 = 0.01;

impl Eos {
    /// Pressure `P(ρ, e)` (Pa, compression positive) and the adiabatic bulk sound speed
    /// (m/s).
    ///
    /// * `reference_density` ρ0 (kg/m³), `density` ρ (kg/m³, > 0);
    /// * `specific_internal_energy` e (J/kg). Mie–Grüneisen uses `E = ρ0·e`, the internal
    ///   energy per unit *initial* volume (J/m³), as LS-DYNA does.
    ///
    /// With μ = ρ/ρ0 − 1:
    ///
    /// **Mie–Grüneisen**, LS-DYNA `*EOS_GRUNEISEN` form (LS-DYNA Keyword User's Manual
    /// Vol. I and Theory Manual, EOS form 4; `docs/reference.md` § Materials). The denominator
    /// is **squared**, as in the LS-DYNA manual; the reference paper prints it unsquared,
    /// which is a typo (only the squared form reproduces the Us = C + S1·up Hugoniot):
    ///
    /// ```text
    /// μ > 0:  P = ρ0C²μ[1 + (1 − γ0/2)μ − (a/2)μ²] / [1 − (S1−1)μ − S2μ²/(μ+1) − S3μ³/(μ+1)²]²
    ///             + (γ0 + aμ)E
    /// μ ≤ 0:  P = ρ0C²μ + (γ0 + aμ)E
    /// ```
    ///
    /// The denominator is clamped at 1e-3, so compression beyond the fit's limit gives a
    /// huge but finite pressure.
    ///
    /// With a > 0 the numerator's −(a/2)μ² wins at large compression: for Al 2024-T3
    /// (S1 = 1.338, γ0 = 2, a = 0.48) the reference curve peaks at μ = 1.62 (231 GPa),
    /// falls to zero at μ = 2.04 and turns negative, before the denominator's zero at
    /// μ = 2.96. A pressure that falls as the material is compressed is thermodynamically
    /// unstable (negative bulk modulus) and lets a particle collapse; in whipple-7.1
    /// fine two rear-wall particles reached 8.5 and 10 ρ0 at zero pressure. The fit
    /// holds to a few hundred GPa (Hugoniot μ ≈ 0.5 at 7 km/s Al on Al), so beyond the
    /// curve's peak μ_p (where its slope changes sign) the reference curve continues
    /// with the ambient bulk modulus: p_ref = p_ref(μ_p) + ρ0C²(μ − μ_p). Below the peak
    /// the form is LS-DYNA's unchanged.
    ///
    /// **Linear**: `P = Kμ` (no energy dependence).
    ///
    /// **Sound speed**: `c² = ∂P/∂ρ|e + (P/ρ²)·∂P/∂e|ρ` with analytic derivatives (quotient
    /// rule on the compression branch; `∂P/∂e|ρ = (γ0 + aμ)ρ0` for Mie–Grüneisen). For the
    /// linear EOS `c² = K/ρ`, which equals `K/ρ0` at the reference density (the exact
    /// tangent of `P = Kμ` is `K/ρ0`; the two agree to the small strains this EOS is
    /// meant for). `c²` is floored at `(0.01·C_ref)²` with `C_ref = C` (Mie–Grüneisen) or
    /// `√(K/ρ0)` (linear), so it is never zero, negative or NaN. The returned speed
    /// belongs to the unclamped EOS pressure.
    #[inline]
    pub fn evaluate(
        &self,
        reference_density: f64,
        density: f64,
        specific_internal_energy: f64,
    ) -> EosState {
        let rho0 = reference_density;
        let mu = density / rho0 - 1.0;
        let (pressure, c2, c_ref) = match self {
            Eos::MieGruneisen(mg) => {
                let e_vol = rho0 * specific_internal_energy;
                let k = rho0 * mg.c * mg.c;
                let gamma = mg.gamma0 + mg.a * mu;
                let (p_ref, dp_ref) = mg.reference_pressure(k, mu);
                let pressure = p_ref + gamma * e_vol;
                // ∂P/∂μ|E = p_ref' + aE; ∂P/∂ρ|e = (∂P/∂μ)/ρ0; ∂P/∂e|ρ = (γ0 + aμ)ρ0.
                let dp_drho = (dp_ref + mg.a * e_vol) / rho0;
                let dp_de = gamma * rho0;
                let c2 = dp_drho + pressure / (density * density) * dp_de;
                (pressure, c2, mg.c)
            }
            Eos::Linear { bulk_modulus } => (
                bulk_modulus * mu,
                bulk_modulus / density,
                (bulk_modulus / rho0).sqrt(),
            ),
        };
        let floor = (SOUND_SPEED_FLOOR * c_ref).powi(2);
        // `!(x >= floor)` also catches NaN.
        let c2 = if c2 >= floor { c2 } else { floor };
        EosState {
            pressure,
            sound_speed: c2.sqrt(),
        }
    }
}

/// Nodes and weights of the 8-point Gauss–Legendre rule on [−1, 1].
const GAUSS_LEGENDRE_8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

impl Eos {
    /// The isentrope through the reference state (ρ0, e = 0, T0): its specific internal
    /// energy e_s(ρ) (J/kg) and its temperature ratio T_s(ρ)/T0 (–), at `density` ρ
    /// (kg/m³) for `reference_density` ρ0.
    ///
    /// Along an isentrope `de = −P dv = P dρ/ρ²`. With μ = ρ/ρ0 − 1 and the Mie–Grüneisen
    /// form of [`Eos::evaluate`], `P = p_ref(μ) + (γ0 + aμ)ρ0 e`, this is the linear
    /// equation
    ///
    /// ```text
    /// de_s/dμ = p_ref(μ)/(ρ0 (1 + μ)²) + B(μ) e_s,   B(μ) = (γ0 + aμ)/(1 + μ)²,
    /// ```
    ///
    /// solved with the integrating factor F(μ) = exp ∫₀^μ B: `e_s(μ) = F(μ) ∫₀^μ
    /// p_ref/(ρ0(1 + μ′)² F(μ′)) dμ′`, the integral by 8-point Gauss–Legendre (the
    /// integrand is smooth; the rule is exact to about 1e-12 relative for |μ| ≤ 0.6).
    /// The Grüneisen parameter of the form is Γ = (1/ρ)(∂P/∂e)_ρ = (γ0 + aμ)/(1 + μ), and
    /// on an isentrope `d ln T = Γ dρ/ρ = B(μ) dμ` (Menikoff 2012, "Complete
    /// Mie–Grüneisen equation of state", LA-UR-12-22592), so T_s/T0 = F(μ) in closed form.
    ///
    /// Linear EOS `P = Kμ` (no thermal pressure, Γ = 0): `e_s = (K/ρ0)[ln(1 + μ) + 1/(1 +
    /// μ) − 1]`, T_s = T0.
    pub fn reference_isentrope(&self, reference_density: f64, density: f64) -> (f64, f64) {
        let rho0 = reference_density;
        let mu = density / rho0 - 1.0;
        match self {
            Eos::MieGruneisen(mg) => {
                let k = rho0 * mg.c * mg.c;
                let half = 0.5 * mu;
                let integral: f64 = GAUSS_LEGENDRE_8
                    .iter()
                    .map(|&(x, w)| {
                        let m = half * (1.0 + x);
                        let p_ref = mg.reference_pressure(k, m).0;
                        w * p_ref / (rho0 * (1.0 + m) * (1.0 + m))
                            * (-mg.isentrope_log_temperature_ratio(m)).exp()
                    })
                    .sum::<f64>()
                    * half;
                let ratio = mg.isentrope_log_temperature_ratio(mu).exp();
                (ratio * integral, ratio)
            }
            Eos::Linear { bulk_modulus } => {
                let mu1 = 1.0 + mu;
                (bulk_modulus / rho0 * (mu1.ln() + 1.0 / mu1 - 1.0), 1.0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn al6061() -> Eos {
        Eos::MieGruneisen(MieGruneisen {
            c: 5328.0,
            s1: 1.4,
            s2: 0.0,
            s3: 0.0,
            gamma0: 1.97,
            a: 0.48,
        })
    }

    /// RK4 on `de/dμ = P(μ, e)/(ρ0(1 + μ)²)` and `d ln T/dμ = (∂P/∂e)_ρ/(ρ0(1 + μ)²)`
    /// from the reference state, with P and ∂P/∂e taken from `evaluate` itself.
    fn isentrope_by_rk4(eos: &Eos, rho0: f64, mu_end: f64) -> (f64, f64) {
        let rate = |mu: f64, e: f64| {
            let rho = rho0 * (1.0 + mu);
            let p = eos.evaluate(rho0, rho, e).pressure;
            let de = 1.0 + e.abs();
            let dp_de = (eos.evaluate(rho0, rho, e + de).pressure - p) / de;
            let scale = rho0 * (1.0 + mu) * (1.0 + mu);
            [p / scale, dp_de / scale]
        };
        let n = 4000;
        let h = mu_end / f64::from(n);
        let (mut mu, mut y) = (0.0, [0.0, 0.0]);
        for _ in 0..n {
            let k1 = rate(mu, y[0]);
            let k2 = rate(mu + 0.5 * h, y[0] + 0.5 * h * k1[0]);
            let k3 = rate(mu + 0.5 * h, y[0] + 0.5 * h * k2[0]);
            let k4 = rate(mu + h, y[0] + h * k3[0]);
            for i in 0..2 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            mu += h;
        }
        (y[0], y[1].exp())
    }

    #[test]
    fn the_reference_isentrope_solves_de_equals_p_dv() {
        let rho0 = 2780.0;
        let al2024 = Eos::MieGruneisen(MieGruneisen {
            c: 5328.0,
            s1: 1.338,
            s2: 0.0,
            s3: 0.0,
            gamma0: 2.0,
            a: 0.48,
        });
        let linear = Eos::Linear { bulk_modulus: 70e9 };
        for eos in [al2024, al6061(), linear] {
            assert_eq!(eos.reference_isentrope(rho0, rho0), (0.0, 1.0));
            for mu in [-0.3, -0.05, 0.1, 0.25, 0.5] {
                let (e, ratio) = eos.reference_isentrope(rho0, rho0 * (1.0 + mu));
                let (e_rk4, ratio_rk4) = isentrope_by_rk4(&eos, rho0, mu);
                assert!(e > 0.0, "{eos:?} μ = {mu}: e_s = {e}");
                assert!(
                    (e - e_rk4).abs() <= 1e-7 * e_rk4,
                    "{eos:?} μ = {mu}: e_s {e} vs {e_rk4}"
                );
                assert!(
                    (ratio - ratio_rk4).abs() <= 1e-7 * ratio_rk4,
                    "{eos:?} μ = {mu}: T_s/T0 {ratio} vs {ratio_rk4}"
                );
            }
        }
    }

    #[test]
    fn reference_state_is_stress_free_with_bulk_speed() {
        let s = al6061().evaluate(2703.0, 2703.0, 0.0);
        assert_eq!(s.pressure, 0.0);
        assert!((s.sound_speed - 5328.0).abs() < 1e-9);
        let lin = Eos::Linear { bulk_modulus: 70e9 };
        let s = lin.evaluate(2700.0, 2700.0, 123.0);
        assert_eq!(s.pressure, 0.0);
        assert!((s.sound_speed - (70e9f64 / 2700.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn branches_meet_continuously_at_reference() {
        let eos = al6061();
        let e = 2e5;
        let lo = eos.evaluate(2703.0, 2703.0 * (1.0 - 1e-9), e);
        let hi = eos.evaluate(2703.0, 2703.0 * (1.0 + 1e-9), e);
        // Across |Δμ| = 2e-9 the pressure moves by about ρ0C²·2e-9, no jump.
        let k = 2703.0 * 5328.0 * 5328.0;
        assert!((hi.pressure - lo.pressure).abs() < 3e-9 * k);
        assert!((hi.sound_speed - lo.sound_speed).abs() < 1e-3);
    }

    #[test]
    fn extreme_states_stay_finite() {
        let eos = al6061();
        for &(ratio, e) in &[
            (3.4, 0.0),   // beyond the denominator's zero at μ = 2.5
            (3.5, 1e8),   // exactly on it
            (100.0, 1e9), // absurd
            (1e-6, 0.0),  // near-vacuum
            (0.3, -1e7),  // strong expansion, negative energy
        ] {
            let s = eos.evaluate(2703.0, 2703.0 * ratio, e);
            assert!(s.pressure.is_finite(), "P at ρ/ρ0 = {ratio}: {s:?}");
            assert!(s.sound_speed.is_finite() && s.sound_speed >= 53.28 * (1.0 - 1e-12));
        }
        // Beyond the denominator's zero the pressure is huge but finite. (Use a = 0: with
        // the paper's a = 0.48 the curve peaks first, at μ ≈ 1.80, and continues from
        // there with the ambient bulk modulus.)
        let no_a = Eos::MieGruneisen(MieGruneisen {
            a: 0.0,
            ..match al6061() {
                Eos::MieGruneisen(mg) => mg,
                Eos::Linear { .. } => unreachable!(),
            }
        });
        let below = no_a.evaluate(2703.0, 2703.0 * 3.49, 0.0);
        let beyond = no_a.evaluate(2703.0, 2703.0 * 3.6, 0.0);
        assert!(below.pressure > 1e14, "{below:?}");
        assert!(
            beyond.pressure.is_finite() && beyond.pressure >= below.pressure,
            "{beyond:?}"
        );
    }
}
