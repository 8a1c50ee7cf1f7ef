//! The per-element update of the FE step ([`update_element`]), in stages: strain rate
//! and stress (Jaumann stress update and EOS through `materials`, bulk viscosity,
//! element energy), stress divergence (the internal nodal forces) and hourglass control
//! (Flanagan–Belytschko), then the element's stable step (see the time-integration
//! notes of [`crate::solver`]).

use std::time::{Duration, Instant};

use hvi_case::fem::{HourglassForm, QuietSettings};
use hvi_materials::tensor::{cauchy, double_dot, symmetric_part};
use hvi_materials::{Material, StressPoint};

use crate::hex8::{self, Gradient};
use crate::solver::Kernel;

/// The parts of the element update that [`Laps`] times.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Phase {
    /// Gather, B operators, velocity gradient, characteristic length, stress divergence,
    /// time step.
    Forces,
    /// Hourglass vectors, generalised stresses and forces.
    Hourglass,
    /// Deviatoric update, bulk viscosity, EOS and energy.
    Stress,
}

/// Phase timer of the element loop: [`NoClock`] in the normal step (compiles to
/// nothing), [`Laps`] in the benchmark's profiled step.
pub(crate) trait Clock: Send {
    /// A clock whose first lap starts now.
    fn start() -> Self;
    /// Charges the time since the previous lap to `phase`.
    fn lap(&mut self, phase: Phase);
}

/// The clock of the normal step.
#[derive(Debug)]
pub(crate) struct NoClock;

impl Clock for NoClock {
    #[inline(always)]
    fn start() -> Self {
        NoClock
    }
    #[inline(always)]
    fn lap(&mut self, _: Phase) {}
}

/// Thread time spent in each [`Phase`] (indexed by the phase).
#[derive(Debug)]
pub(crate) struct Laps {
    last: Instant,
    pub(crate) spent: [Duration; 3],
}

impl Clock for Laps {
    fn start() -> Self {
        Laps {
            last: Instant::now(),
            spent: [Duration::ZERO; 3],
        }
    }
    fn lap(&mut self, phase: Phase) {
        let now = Instant::now();
        self.spent[phase as usize] += now - self.last;
        self.last = now;
    }
}

/// Mutable state of one element for [`update_element`].
pub(crate) struct ElementState<'a> {
    pub(crate) volume: &'a mut f64,
    pub(crate) point: &'a mut StressPoint,
    pub(crate) pressure: &'a mut f64,
    pub(crate) viscosity: &'a mut f64,
    pub(crate) energy: &'a mut f64,
    pub(crate) hourglass: &'a mut [[f64; 4]; 3],
    pub(crate) hourglass_energy: &'a mut f64,
    pub(crate) sound_speed: &'a mut f64,
    pub(crate) dt: &'a mut f64,
    pub(crate) force: &'a mut [[f64; 3]; 8],
}

/// One element from t^n to t^{n+1}, in three stages: [`strain_rate_and_stress`],
/// [`stress_divergence`] (the internal forces) and [`hourglass`] (the
/// Flanagan–Belytschko hourglass forces), then its [`stable_step`]. `x` holds the node
/// positions at t^{n+1}, `v` the velocities at t^{n+½}.
///
/// `Ok` carries the specific internal energy the element has if it is removed at
/// t^{n+1} (J/kg): then only its forces at t^n worked over the step, half the
/// trapezoid, `e^n + ½ (Δt V S^n:D − (P^n + q^{n−½}) ΔV)/m`. `Err(volume)` when it
/// inverts. `(mass, reference_volume)`: the element's mass (kg) and its volume at the
/// reference density (m³).
///
/// `rest` tells whether the update was a fixed point at rest (see [`at_rest`]): every
/// node velocity zero and every output equal to its input.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn update_element<C: Clock>(
    k: &Kernel,
    mat: &Material,
    conn: &[u32; 8],
    (mass, reference_volume): (f64, f64),
    x: &[[f64; 3]],
    v: &[[f64; 3]],
    dt: f64,
    mut st: ElementState<'_>,
    rest: &mut bool,
    clock: &mut C,
) -> Result<f64, f64> {
    let nodes = Nodes::gather(conn, x, v);
    let still = nodes.v.iter().flatten().all(|&c| c == 0.0);
    let before = still.then(|| Outputs::of(&st));
    let shape = Shape::new(&nodes, dt)?;
    clock.lap(Phase::Forces);
    let stressed = strain_rate_and_stress(k, mat, (mass, reference_volume), &shape, dt, &mut st);
    clock.lap(Phase::Stress);
    stress_divergence(&shape.now, &mut st);
    clock.lap(Phase::Forces);
    hourglass(k, &nodes, &shape, &stressed, dt, &mut st);
    clock.lap(Phase::Hourglass);
    *st.dt = stable_step(k, shape.length, stressed.sound_speed, stressed.volume_rate);
    *rest = before.is_some_and(|b| b == Outputs::of(&st));
    clock.lap(Phase::Forces);
    Ok(stressed.energy_if_removed)
}

/// An element's node positions x^{n+1} and velocities v^{n+½}, by component
/// (`x[i][I]`).
struct Nodes {
    x: [[f64; 8]; 3],
    v: [[f64; 8]; 3],
}

impl Nodes {
    #[inline(always)]
    fn gather(conn: &[u32; 8], x: &[[f64; 3]], v: &[[f64; 3]]) -> Self {
        // Filled as locals: zeroing the struct's fields in place costs a memset call.
        let mut xn = [[0.0; 8]; 3];
        let mut vn = [[0.0; 8]; 3];
        for (a, &n) in conn.iter().enumerate() {
            let (p, u) = (x[n as usize], v[n as usize]);
            for i in 0..3 {
                xn[i][a] = p[i];
                vn[i][a] = u[i];
            }
        }
        Nodes { x: xn, v: vn }
    }
}

/// The element's shape over the step: what the stages share.
struct Shape {
    /// B and V at x^{n+1}.
    now: Gradient,
    /// B and V at the mid-step shape x^{n+½} = x^{n+1} − ½ Δt v^{n+½}.
    half: Gradient,
    /// Velocity gradient L at x^{n+½} (1/s).
    l: [[f64; 3]; 3],
    /// Characteristic length L_e at x^{n+1} (m).
    length: f64,
}

impl Shape {
    /// `Err(volume)` when the element inverts at x^{n+1} or x^{n+½}.
    #[inline(always)]
    fn new(nodes: &Nodes, dt: f64) -> Result<Self, f64> {
        let mut xh = nodes.x;
        for i in 0..3 {
            for a in 0..8 {
                xh[i][a] -= 0.5 * dt * nodes.v[i][a];
            }
        }
        let half = Gradient::new(&xh);
        let now = Gradient::new(&nodes.x);
        if !(now.volume > 0.0 && half.volume > 0.0) {
            return Err(now.volume);
        }
        let l = half.velocity_gradient(&nodes.v);
        let length = hex8::characteristic_length(&nodes.x, now.volume);
        Ok(Shape {
            now,
            half,
            l,
            length,
        })
    }
}

/// What [`strain_rate_and_stress`] found that the later stages need.
struct Stressed {
    /// ρ^{n+1} (kg/m³).
    density: f64,
    /// Longitudinal wave speed c^{n+1} (m/s).
    sound_speed: f64,
    /// Volumetric strain rate tr D = tr L (1/s).
    volume_rate: f64,
    /// The specific internal energy if the element is removed at t^{n+1} (J/kg).
    energy_if_removed: f64,
}

/// Strain rate and stress: D = sym L at x^{n+½}, the Jaumann deviatoric update of the
/// material, the bulk viscosity q (LS-DYNA theory manual, "Bulk viscosity", compression
/// only), the EOS pressure with the internal energy by the trapezoid rule (predicted
/// with P^n, corrected with ½(P^n + P^{n+1})), and the wave speed. Writes the element's
/// stress point, volume, pressure, viscosity, energy and sound speed.
#[inline(always)]
fn strain_rate_and_stress(
    k: &Kernel,
    mat: &Material,
    (mass, reference_volume): (f64, f64),
    shape: &Shape,
    dt: f64,
    st: &mut ElementState<'_>,
) -> Stressed {
    let (l, half, volume, length) = (&shape.l, &shape.half, shape.now.volume, shape.length);
    // ρ0 V0 / V rather than m / V: exactly ρ0 at the first shape (see `Elements`).
    let rho = mat.density * (reference_volume / volume);
    let e_old = *st.energy;
    let s_old = st.point.deviatoric;
    let _plastic_work = mat.update_deviatoric(st.point, l, dt, rho, e_old, *st.pressure);
    let d = symmetric_part(l);
    let mut s_mid = [0.0; 6];
    for i in 0..6 {
        s_mid[i] = 0.5 * (s_old[i] + st.point.deviatoric[i]);
    }
    let dev_work = dt * half.volume * double_dot(&s_mid, &d);

    let c_old = *st.sound_speed;
    let tr_d = l[0][0] + l[1][1] + l[2][2];
    let q = if tr_d < 0.0 {
        rho * length * (k.q_quadratic * length * tr_d * tr_d - k.q_linear * c_old * tr_d)
    } else {
        0.0
    };
    let dv = volume - *st.volume;
    let p_old = *st.pressure;
    let e_pred = e_old + (dev_work - (p_old + q) * dv) / mass;
    let eos = mat.pressure(rho, e_pred, st.point);
    let p_new = eos.pressure;
    let e_new =
        e_old + (dev_work - (0.5 * (p_old + p_new) + 0.5 * (*st.viscosity + q)) * dv) / mass;
    let e_removed = e_old
        + 0.5 * (dt * half.volume * double_dot(&s_old, &d) - (p_old + *st.viscosity) * dv) / mass;
    let c = mat.longitudinal_wave_speed(eos.sound_speed, rho);
    *st.volume = volume;
    *st.pressure = p_new;
    *st.viscosity = q;
    *st.energy = e_new;
    *st.sound_speed = c;
    Stressed {
        density: rho,
        sound_speed: c,
        volume_rate: tr_d,
        energy_if_removed: e_removed,
    }
}
/// Stress divergence, the internal nodal forces of the one-point element:
/// f_iI = −σ_ij B_jI with σ = S − (P + q) 1 at t^{n+1} and the mean-strain B of
/// [`Gradient`] at x^{n+1}. Overwrites the element's forces.
#[inline(always)]
fn stress_divergence(now: &Gradient, st: &mut ElementState<'_>) {
    let sig = cauchy(&st.point.deviatoric, *st.pressure + *st.viscosity);
    let s3 = [
        [sig[0], sig[3], sig[5]],
        [sig[3], sig[1], sig[4]],
        [sig[5], sig[4], sig[2]],
    ];
    // Written in place: a local [[f64; 3]; 8] copied out at the end costs a memcpy call.
    for (a, fa) in st.force.iter_mut().enumerate() {
        for i in 0..3 {
            fa[i] = -(s3[i][0] * now.b[0][a] + s3[i][1] * now.b[1][a] + s3[i][2] * now.b[2][a]);
        }
    }
}

/// Hourglass control: the Flanagan–Belytschko hourglass forces (Flanagan & Belytschko
/// 1981, "A uniform strain hexahedron and quadrilateral with orthogonal hourglass
/// control", Int. J. Numer. Meth. Eng. 17, 679–706), added to the element's forces.
///
/// The hourglass shape vectors γ_αI ([`Gradient::hourglass_vectors`], eq. 51) pick the
/// hourglass part out of the nodal velocities, the mode rates
///
/// q̇_iα = Σ_I v_iI γ_αI  (α = 1..4),
///
/// and a generalised hourglass stress Q_iα resists them through the nodal forces
///
/// f_iI ← f_iI − Σ_α Q_iα γ_αI  ([`hex8::add_hourglass_forces`]),
///
/// which do the work Σ Q_iα q̇_iα Δt per step, booked as hourglass energy. Q is, by
/// [`HourglassForm`], with κ the hourglass coefficient and c the longitudinal wave
/// speed:
///
/// - viscous: Q_iα = (κ/4) ρ c V^{2/3} q̇_iα (LS-DYNA theory manual, hourglass type 2,
///   with the Flanagan–Belytschko γ vectors);
/// - stiffness: Q_iα^{n+1} = Q_iα^n + κ ρc² (B:B)/(8V) Δt q̇_iα (eq. 56, with the
///   longitudinal modulus ρc² for λ + 2μ). For a cube of side h a pure mode
///   u_iI = a Γ_αI meets a nodal stiffness 8 · κ ρc² (1.5 h⁴)/(8 h³) = 1.5 κ ρc² h.
///   Q is not rotated with the element (small rotations assumed); its work is
///   ½(Q^n + Q^{n+1}) Δt q̇.
#[inline(always)]
fn hourglass(
    k: &Kernel,
    nodes: &Nodes,
    shape: &Shape,
    stressed: &Stressed,
    dt: f64,
    st: &mut ElementState<'_>,
) {
    let g = &shape.now;
    let (rho, c, volume) = (stressed.density, stressed.sound_speed, g.volume);
    let gamma = g.hourglass_vectors(&nodes.x);
    let qdot = hex8::hourglass_rates(&gamma, &nodes.v);
    let qh = match k.hourglass_form {
        HourglassForm::Viscous => {
            let coef = 0.25 * k.hourglass_coefficient * rho * c * volume.cbrt().powi(2);
            let mut qh = [[0.0; 4]; 3];
            let mut w = 0.0;
            for i in 0..3 {
                for al in 0..4 {
                    qh[i][al] = coef * qdot[i][al];
                    w += qh[i][al] * qdot[i][al];
                }
            }
            *st.hourglass_energy += dt * w;
            qh
        }
        HourglassForm::Stiffness => {
            let stiff = k.hourglass_coefficient * rho * c * c * g.b_squared() / (8.0 * volume);
            let mut w = 0.0;
            for i in 0..3 {
                for al in 0..4 {
                    let old = st.hourglass[i][al];
                    let dq = dt * qdot[i][al];
                    let new = old + stiff * dq;
                    st.hourglass[i][al] = new;
                    w += 0.5 * (old + new) * dq;
                }
            }
            *st.hourglass_energy += w;
            *st.hourglass
        }
    };
    hex8::add_hourglass_forces(&qh, &gamma, st.force);
}

/// Stable step of the element: L_e / (Q + √(Q² + c²)), Q = C1 c + C0 L_e |ε̇v| in
/// compression (ε̇v = tr D < 0), Q = 0 otherwise (LS-DYNA theory manual, "Time step
/// control").
#[inline(always)]
fn stable_step(k: &Kernel, length: f64, c: f64, tr_d: f64) -> f64 {
    let qb = if tr_d < 0.0 {
        k.q_linear * c + k.q_quadratic * length * tr_d.abs()
    } else {
        0.0
    };
    length / (qb + (qb * qb + c * c).sqrt())
}

/// What [`update_element`] writes, compared by value (`==`, so ±0 count as equal).
#[derive(Clone, Copy, PartialEq)]
struct Outputs {
    volume: f64,
    point: StressPoint,
    pressure: f64,
    viscosity: f64,
    energy: f64,
    hourglass: [[f64; 4]; 3],
    hourglass_energy: f64,
    sound_speed: f64,
    dt: f64,
    force: [[f64; 3]; 8],
}

impl Outputs {
    #[inline(always)]
    fn of(st: &ElementState<'_>) -> Self {
        Outputs {
            volume: *st.volume,
            point: *st.point,
            pressure: *st.pressure,
            viscosity: *st.viscosity,
            energy: *st.energy,
            hourglass: *st.hourglass,
            hourglass_energy: *st.hourglass_energy,
            sound_speed: *st.sound_speed,
            dt: *st.dt,
            force: *st.force,
        }
    }
}

/// Whether an element may skip its update: its last update was a fixed point at rest
/// (`rest`, from [`update_element`]) and all its nodes are still at rest.
///
/// Exactness. With every nodal velocity zero, x^{n+½} = x^{n+1} = x^n (the node update
/// adds Δt·0), so B, V, L_e and the hourglass vectors are those of the last update; L = 0
/// and q̇ = 0, hence D = W = 0, q = 0, ΔV = 0, and every term in which Δt appears is Δt
/// times a zero (trial stress increment, deviatoric work, hourglass increment and work).
/// The update is then a function of the element state alone, F(state), and the last
/// update found F(state) = state. Applying F again gives the same state, and so on for as
/// long as the nodes stay at rest: skipping leaves exactly what the updates would have
/// written. (Zeros may differ in sign between the two, and a signed zero only ever meets
/// sums, products and square roots here, never a division or a comparison that could
/// tell them apart.) The erosion test is a function of the same unchanged state, and it
/// was false after the last update. Example: an untouched element (S = 0, Q = 0, q = 0,
/// e = 0, P = P(ρ0, 0) = 0 at ρ = ρ0) has σ = 0 and f = −σ·B − Q·γ = 0 (see the tests).
#[inline(always)]
pub(crate) fn at_rest(rest: bool, conn: &[u32; 8], v: &[[f64; 3]]) -> bool {
    rest && conn
        .iter()
        .all(|&n| v[n as usize].iter().all(|&c| c == 0.0))
}

/// Whether an element counts as not yet reached under `fem.quiet`: no node faster than
/// `q.velocity` and every deviatoric stress component, the pressure and the bulk
/// viscosity within `q.stress`. Such an element keeps its state and nodal forces for
/// the step, as one [`at_rest`] does, but this skip is not exact: the strain that its
/// nodes' slow motion makes meanwhile never becomes stress (at 1 mm/s a node moves
/// 1e-11 m in a 10 ns step, a strain of 2e-8 across a 0.5 mm element), and its forces,
/// held, push on nodes that move.
#[inline(always)]
pub(crate) fn quiet(
    q: &QuietSettings,
    conn: &[u32; 8],
    v: &[[f64; 3]],
    point: &StressPoint,
    pressure: f64,
    viscosity: f64,
) -> bool {
    let v2 = q.velocity * q.velocity;
    pressure.abs() <= q.stress
        && viscosity.abs() <= q.stress
        && point.deviatoric.iter().all(|s| s.abs() <= q.stress)
        && conn.iter().all(|&n| {
            let u = v[n as usize];
            u[0] * u[0] + u[1] * u[1] + u[2] * u[2] <= v2
        })
}
