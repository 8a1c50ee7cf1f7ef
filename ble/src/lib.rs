//! Ballistic-limit equations (BLEs) for spacecraft shields, to set beside the simulations:
//! the critical projectile diameter d_c(V) that just perforates a shield's rear wall, and
//! the verdict for a given projectile. For comparison only; nothing in the simulation is
//! calibrated on them.
//!
//! One equation so far: the NASA JSC Whipple shield BLE as Ryan & Christiansen (2011)
//! give it, in [`JscWhipple`], with the modified form of Ryan & Schonberg (2024) as an
//! option.
//!
//! ```
//! use hvi_ble::{perforates, critical_diameter, Projectile, WhippleShield};
//!
//! // The Airbus Whipple shield: 0.8 mm Al 2024-T3 bumper, 60 mm gap, 0.8 mm rear wall.
//! let shield = WhippleShield {
//!     bumper_thickness_m: 0.8e-3,
//!     bumper_density_kg_m3: 2780.0,
//!     rear_wall_thickness_m: 0.8e-3,
//!     rear_wall_density_kg_m3: 2780.0,
//!     rear_wall_yield_stress_pa: 369.0e6,
//!     spacing_m: 60.0e-3,
//! };
//! let projectile = Projectile { density_kg_m3: 2780.0, velocity_m_s: 7100.0, impact_angle_rad: 0.0 };
//! let d_c = critical_diameter(&shield, &projectile)?;
//! assert!(d_c > 1.0e-3 && d_c < 3.0e-3);
//! assert!(perforates(&shield, &projectile, 5.0e-3)?); // the 5 mm sphere of the test
//! # Ok::<(), hvi_ble::BleError>(())
//! ```
//!
//! # Units
//!
//! The API is SI: [`WhippleShield`] and [`Projectile`] in m, kg/m³, Pa, m/s and rad, the
//! critical diameter in m. The equation is empirical and written in other units; the
//! conversion is inside, and [`equations`] holds the equations in their own units.
//!
//! | quantity | API | equation | conversion |
//! | --- | --- | --- | --- |
//! | t_b, t_w, S, d | m | cm | × 100 |
//! | ρ_p, ρ_b | kg/m³ | g/cm³ | ÷ 1000 |
//! | σ (rear-wall yield) | Pa | ksi | ÷ 6.894 757 293 168 361 × 10⁶ ([`equations::PA_PER_KSI`], exact) |
//! | V | m/s | km/s | ÷ 1000 |
//! | m_p | — | g | — |
//! | θ | rad | rad | — |
//!
//! # The JSC Whipple BLE
//!
//! Symbols: t_b bumper thickness, ρ_b bumper density, t_w rear-wall thickness, σ rear-wall
//! yield stress, S spacing between bumper and rear wall, ρ_p projectile density, d
//! projectile diameter, V impact speed, θ impact angle from the normal. Units as in the
//! table (cm, g/cm³, ksi, km/s); every constant below assumes them.
//!
//! **Obliquity limit.** θ is replaced by θ_e = min(θ, 65°) everywhere; cos θ below means
//! cos θ_e.
//!
//! **Regime bounds.** Both depend on the obliquity:
//!
//! ```text
//! ballistic       V ≤ V_LV
//! shatter         V_LV < V < V_HV
//! hypervelocity   V ≥ V_HV
//!
//! V_HV = 7 km/s / cos θ
//! V_LV = V_sh / cos θ,   V_sh = 2.6 km/s                   for t_b/d_LV ≥ 0.16
//!                        V_sh = 1.436 (t_b/d_LV)^(−1/3) km/s  for t_b/d_LV < 0.16
//! ```
//!
//! V_sh is the normal velocity of projectile-fragmentation onset (Piekutowski), and d_LV
//! the ballistic critical diameter at V_LV itself, so V_LV is the solution of
//! V_LV cos θ = V_sh(t_b / d_c,ballistic(V_LV)); it has a closed form
//! ([`equations::low_velocity_transition_km_s`]). V_LV is limited to V_HV.
//!
//! **Ballistic regime**, V ≤ V_LV (the projectile stays intact):
//!
//! ```text
//! d_c = [ (t_w (σ/40)^(1/2) + t_b) / (0.6 cos^(5/3)θ ρ_p^(1/2) V^(2/3)) ]^(18/19)
//! ```
//!
//! **Hypervelocity regime**, V ≥ V_HV (the projectile melts or vaporises):
//!
//! ```text
//! d_c = 3.918 F2*^(−2/3) t_w^(2/3) S^(1/3) (σ/70)^(1/3) / (ρ_p^(1/3) ρ_b^(1/9) (V cos θ)^(2/3))
//! ```
//!
//! **Shatter regime**, V_LV < V < V_HV (the projectile fragments): linear interpolation in
//! V between the ballistic d_c at V_LV and the hypervelocity d_c at V_HV,
//!
//! ```text
//! d_c = d_c(V_LV) + (d_c(V_HV) − d_c(V_LV)) (V − V_LV) / (V_HV − V_LV)
//! ```
//!
//! so d_c is continuous at both bounds.
//!
//! **The F2\* de-rating for thin bumpers.** A bumper thinner than the critical ratio
//! (t_b/d)_crit fragments the projectile less, and F2* ≥ 1 (usually) lowers d_c:
//!
//! ```text
//! F2* = 1                                                       for t_b/d ≥ (t_b/d)_crit
//! F2* = r_S/D − 2 (t_b/d)/(t_b/d)_crit (r_S/D − 1)
//!             + ((t_b/d)/(t_b/d)_crit)² (r_S/D − 1)            for t_b/d < (t_b/d)_crit
//!     = 1 + (r_S/D − 1) (1 − (t_b/d)/(t_b/d)_crit)²
//!
//! (t_b/d)_crit = 0.25 for S/d < 30,  0.20 for S/d ≥ 30
//!
//! r_S/D   = t_w,0 / t_w,NNO                       (at V = V_HV)
//! t_w,0   = 0.6 d^(19/18) cos^(5/3)θ ρ_p^(1/2) V^(2/3) / (σ/40)^(1/2)
//! t_w,NNO = 0.16 d^(1/2) (ρ_p ρ_b)^(1/6) m_p^(1/3) V cos θ S^(−1/2) (70/σ)^(1/2)
//! m_p     = π d³ ρ_p / 6                          (g)
//! ```
//!
//! t_w,0 is the rear wall the ballistic equation needs without a bumper, t_w,NNO the one
//! Christiansen's non-optimum (NNO) Whipple equation needs behind an optimum bumper
//! (c_w = 0.16 cm²·s/(g^(2/3)·km)); σ cancels in their ratio. F2* runs from r_S/D with no
//! bumper to 1 at the critical bumper, continuously and with zero slope. The constant
//! 3.918 is the NNO equation solved for d, 3.918 = (0.16 (π/6)^(1/3))^(−2/3), with the
//! sphere mass above.
//!
//! **Solving the hypervelocity equation.** F2* depends on d, so the equation is implicit:
//! h(d) = d F2*(d)^(2/3) = D_0, with D_0 the F2* = 1 diameter. h increases with d on each
//! side of the S/d = 30 switch (with r_S/D ∝ d^(−4/9) its derivative is positive; in the
//! modified form, whose (t_b/d)_crit also varies with d, wherever r_S/D ≥ 1), and d_c is
//! the smallest diameter with h(d) ≥ D_0, found by bisection to machine precision.
//! At the switch h jumps (upwards when r_S/D > 1); where it jumps over D_0 the equation
//! has no root (pyBLOSSUM reports an error there) and d_c = S/30, where the verdict
//! changes.
//!
//! # The modified JSC Whipple BLE
//!
//! [`Formulation::RyanSchonberg2024`], as pyBLOSSUM's `BLE_JSCwhipple_mod.py` states it
//! with Ryan & Schonberg (2024) as its source, changes three things:
//!
//! 1. (t_b/d)_crit is interpolated linearly in S/d between 0.25 at S/d ≤ 15 and 0.20 at
//!    S/d ≥ 30 (no switch, no gap);
//! 2. (t_b/d)_crit is multiplied by ρ_p/ρ_b;
//! 3. in the hypervelocity regime r_S/D takes the impact velocity V instead of V_HV
//!    (Squire et al., NASA/TM-2015-218780). The shatter interpolation still uses d_c at
//!    V_HV, so d_c stays continuous.
//!
//! # Sources
//!
//! - S. Ryan, E. L. Christiansen (2011), "A ballistic limit analysis programme for
//!   shielding against micrometeoroids and orbital debris", Acta Astronautica 69,
//!   245–257; and its report NASA/TM-2009-214789 (Ryan & Christiansen, "Micrometeoroid and
//!   Orbital Debris (MMOD) Shield Ballistic Limit Analysis Program", 2010). The equations
//!   above are in the form pyBLOSSUM implements with this paper as its reference; the
//!   paper's own text was not at hand when this crate was written.
//! - S. Ryan, W. P. Schonberg (2024), "A review of Whipple shield ballistic limit
//!   equations", International Journal of Impact Engineering 187, 104899 (the modified
//!   form).
//! - E. L. Christiansen (1993), "Design and performance equations for advanced meteoroid
//!   and debris shields", Int. J. Impact Eng. 14, 145–156 (the NNO equation, c_w = 0.16).
//! - pyBLOSSUM, S. Ryan, <https://github.com/shannonjryan/pyBLOSSUM> (MIT licence):
//!   `BLEs/BLE_JSCwhipple.py`, `BLEs/BLE_JSCwhipple_mod.py`, `BLEs/solver_utils.py`.
//!
//! # Differences from pyBLOSSUM
//!
//! This crate follows the equations; [`JscWhipple::pyblossum`] reproduces pyBLOSSUM where
//! they differ, for the comparison:
//!
//! 1. **Projectile mass in r_S/D.** pyBLOSSUM computes m_p = π (d/2)³ ρ_p = π d³ ρ_p / 8,
//!    the 4/3 of the sphere volume missing, undocumented. It is inconsistent with the
//!    3.918 of the same NNO equation, which assumes π d³ ρ_p / 6. The sphere mass makes
//!    r_S/D (4/3)^(1/3) = 1.10 times smaller and d_c larger wherever F2* ≠ 1: by up to
//!    (4/3)^(6/19) − 1 = 9.5 % in the limit of a vanishing bumper (F2* → r_S/D ∝
//!    d^(−4/9)), by 1.3 % at most on pyBLOSSUM's curves below ([`ProjectileMass`]).
//! 2. **Ballistic–shatter boundary.** pyBLOSSUM's `vLV_solve_piek` intersects the ballistic
//!    curve with d = t_b / (V/1.436)^(1/3), which is not the inverse of its own onset law
//!    V = 1.436 (t_b/d)^(−1/3); with its search bounds (1.854 to 50 km/s) the intersection
//!    always has t_b/d > 1 ≥ 0.16, so it always returns V_LV = 2.6 km/s / cos θ. Here V_LV
//!    solves the onset law. The two agree wherever t_b/d_LV ≥ 0.16 (every pyBLOSSUM curve
//!    below); for thinner bumpers V_LV here is higher ([`ShatterOnset`]).
//! 3. **The S/d = 30 gap** (original form). pyBLOSSUM raises an error where the
//!    hypervelocity equation has no root; here d_c = S/30 there. Where both sides have a
//!    root (possible only for r_S/D < 1 at the switch) pyBLOSSUM takes the one nearer
//!    D_0, this crate the smaller.
//! 4. **ksi.** pyBLOSSUM converts MPa × 0.145038; here the exact 1/6.894 757 (a relative
//!    difference of 1.6 × 10⁻⁶ in σ).
//! 5. **MLI.** pyBLOSSUM adds optional multi-layer insulation terms (an areal density
//!    added to the bumper, or an internal blanket's shift of d_c and V_LV = 2 km/s /
//!    cos θ). Not implemented.
//!
//! # Comparison with pyBLOSSUM
//!
//! The integration tests evaluate this crate at every stored velocity of pyBLOSSUM's
//! JSC-family Whipple curves (`validation/baselines.csv`, configurations in
//! `validation/cases.json`; copied to `tests/data/`) and require agreement within 0.2 %.
//! Those curves are of the *modified* BLE: pyBLOSSUM's `whipple.xlsx` workbook maps its
//! cases C and D to `modified_jsc` and E–G to the Reimerdes BLE (a different equation, not
//! implemented here); no stored curve is of the original form. The original form is
//! checked against the single points of pyBLOSSUM's solver fixture
//! (`validation/tests/fixtures/whipple_solver_baseline.json`) for the same 0.2 %.
//!
//! | pyBLOSSUM data | formulation | velocities | max \|Δd_c\|/d_c, [`JscWhipple::pyblossum`] | with the sphere mass |
//! | --- | --- | --- | --- | --- |
//! | `whipple_C` (0°, 0.46 mm bumper, S = 100 mm) | modified | 150 (0.1–15 km/s) | 0.109 % | 1.32 % |
//! | `whipple_D` (45°, 0.79 mm bumper, S = 50.8 mm) | modified | 150 (0.1–15 km/s) | 0.115 % | 1.28 % |
//! | fixture, 0°/45°/65° | original | 15 (0.5–20 km/s) | 0.050 % | 0.50 % |
//! | fixture, 0°/45°/65° | modified | 15 (0.5–20 km/s) | 0.024 % | 0.21 % |
//!
//! The remaining differences under the pyBLOSSUM options are pyBLOSSUM's solver
//! tolerance: its stored curves came from SLSQP runs that stop early (its own regression
//! tolerance for these curves is 0.15 %); this crate brackets the root to machine
//! precision.

pub mod equations;
pub mod whipple;

pub use whipple::{
    BallisticLimit, BleError, Formulation, JscWhipple, Projectile, ProjectileMass, Regime,
    ShatterOnset, Transitions, WhippleShield, critical_diameter, effective_angle_rad, perforates,
};
