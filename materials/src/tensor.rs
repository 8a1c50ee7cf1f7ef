//! Small symmetric-tensor helpers in Voigt order `[xx, yy, zz, xy, yz, zx]`.
//!
//! The shear entries are the *tensor* components (σxy, not the engineering γxy = 2εxy),
//! so every contraction counts them twice. All functions are allocation-free and
//! `#[inline]`: they sit on the per-particle, per-step path of both solvers.
//!
//! Each function with a natural nalgebra counterpart (`Matrix3<f64>`, `SymmetricEigen`)
//! was measured against it (docs/bench/tensor.md, `materials/benches/tensor.rs`): every
//! closed form here is either faster or gives the same bits at the same cost, and those
//! read no better expanded from Voigt storage to 3 × 3, so all of them stay hand-written
//! and nalgebra is only a dev-dependency, for the benchmark.

/// Symmetric 3×3 tensor stored as `[xx, yy, zz, xy, yz, zx]` (tensor shear components).
pub type Sym3 = [f64; 6];

/// Velocity gradient `L[i][j] = ∂v_i/∂x_j` (1/s).
pub type VelocityGradient = [[f64; 3]; 3];

/// Voigt slot of the tensor component `(i, j)`.
const VOIGT: [[usize; 3]; 3] = [[0, 3, 5], [3, 1, 4], [5, 4, 2]];

/// Trace `s_xx + s_yy + s_zz`.
///
/// Closed form kept: nalgebra's `Matrix3::trace` gives the same bits at the same cost
/// (11 instructions a call against 10; 5.3 against 6.0 ns, within the noise; measured
/// 2026-12-24 with `cargo bench -p hvi-materials --features nalgebra-bench --bench tensor` and its callgrind
/// mode, docs/bench/tensor.md), and reads no better on the Voigt storage, which it
/// would first expand to 3 × 3.
#[inline]
pub fn trace(s: &Sym3) -> f64 {
    s[0] + s[1] + s[2]
}

/// Deviatoric part `s − (tr s / 3) I`.
///
/// Closed form kept: nalgebra's `m − I tr m / 3` gives the same bits but takes 58
/// instructions a call against 28 (36.6 against 14.5 ns; measured 2026-12-24 with
/// `cargo bench -p hvi-materials --features nalgebra-bench --bench tensor` and its callgrind mode,
/// docs/bench/tensor.md).
#[inline]
pub fn deviator(s: &Sym3) -> Sym3 {
    let m = trace(s) / 3.0;
    [s[0] - m, s[1] - m, s[2] - m, s[3], s[4], s[5]]
}

/// Full contraction `a : b = Σᵢⱼ aᵢⱼ bᵢⱼ` (each shear product counted twice).
///
/// Closed form kept: nalgebra's `Matrix3::dot` costs the same (31 instructions a call;
/// 11.4 against 10.0 ns) but sums in another order, so it differs in the last bit on
/// 56 % of random tensors (measured 2026-12-24 with `cargo bench -p hvi-materials --features nalgebra-bench
/// --bench tensor` and its callgrind mode, docs/bench/tensor.md): not worth moving the
/// solvers' results.
#[inline]
pub fn double_dot(a: &Sym3, b: &Sym3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + 2.0 * (a[3] * b[3] + a[4] * b[4] + a[5] * b[5])
}

/// Von Mises equivalent stress `√(3/2 s′ : s′)` of the deviatoric part `s′` of `s`
/// (Pa when `s` is a stress). For a uniaxial stress σ it returns |σ|.
///
/// Closed form kept: nalgebra's `(1.5 ‖dev s‖²)^½` takes 63 instructions a call against
/// 36 (104 against 20.5 ns: its sum of squares is one serial chain) and differs in the
/// last bit on 18 % of random tensors (measured 2026-12-24 with `cargo bench -p
/// hvi-materials --features nalgebra-bench --bench tensor` and its callgrind mode, docs/bench/tensor.md).
#[inline]
pub fn von_mises(s: &Sym3) -> f64 {
    let d = deviator(s);
    (1.5 * double_dot(&d, &d)).sqrt()
}

/// Cauchy stress `σ = S − P I` from the deviatoric stress `S` and the pressure `P`
/// (compression positive).
///
/// Closed form kept: nalgebra's `S − P I` gives the same bits at the same cost (20
/// instructions a call; 10.6 against 10.4 ns; measured 2026-12-24 with `cargo bench -p
/// hvi-materials --features nalgebra-bench --bench tensor` and its callgrind mode, docs/bench/tensor.md); it
/// reads no better once it has to expand the Voigt storage to 3 × 3 and back.
#[inline]
pub fn cauchy(deviatoric: &Sym3, pressure: f64) -> Sym3 {
    let s = deviatoric;
    [
        s[0] - pressure,
        s[1] - pressure,
        s[2] - pressure,
        s[3],
        s[4],
        s[5],
    ]
}

/// Rate of deformation `D = ½ (L + Lᵀ)` (1/s).
///
/// Closed form kept: nalgebra's `½ (L + Lᵀ)` gives the same bits at the same cost (30
/// instructions a call against 29; 13.3 against 14.5 ns, within the noise; measured
/// 2026-12-24 with `cargo bench -p hvi-materials --features nalgebra-bench --bench tensor` and its callgrind
/// mode, docs/bench/tensor.md); it reads no better once it has to convert to `Matrix3`
/// and back to Voigt.
#[inline]
pub fn symmetric_part(l: &VelocityGradient) -> Sym3 {
    [
        l[0][0],
        l[1][1],
        l[2][2],
        0.5 * (l[0][1] + l[1][0]),
        0.5 * (l[1][2] + l[2][1]),
        0.5 * (l[2][0] + l[0][2]),
    ]
}

/// `W S − S W` for the spin `W = ½ (L − Lᵀ)` and a symmetric `S`: the rotation terms of
/// the Jaumann rate (`Ṡ = S^∇ + W S − S W`). The result is symmetric and traceless.
///
/// Closed form kept: nalgebra's `W S − S W` on `Matrix3` gives the same bits but takes
/// 156 instructions a call against 114 (53.9 against 40.2 ns, +35 %; measured
/// 2026-12-24 with `cargo bench -p hvi-materials --features nalgebra-bench --bench tensor` and its callgrind
/// mode, docs/bench/tensor.md).
#[inline]
pub fn spin_commutator(l: &VelocityGradient, s: &Sym3) -> Sym3 {
    // W is skew: W = [[0, w01, w02], [-w01, 0, w12], [-w02, -w12, 0]].
    let mut w = [[0.0; 3]; 3];
    for (i, row) in w.iter_mut().enumerate() {
        for (j, wij) in row.iter_mut().enumerate() {
            *wij = 0.5 * (l[i][j] - l[j][i]);
        }
    }
    // M = W S; then W S − S W = M + Mᵀ because (W S)ᵀ = S Wᵀ = −S W.
    let m = |i: usize, j: usize| -> f64 {
        w[i][0] * s[VOIGT[0][j]] + w[i][1] * s[VOIGT[1][j]] + w[i][2] * s[VOIGT[2][j]]
    };
    [
        2.0 * m(0, 0),
        2.0 * m(1, 1),
        2.0 * m(2, 2),
        m(0, 1) + m(1, 0),
        m(1, 2) + m(2, 1),
        m(2, 0) + m(0, 2),
    ]
}

/// Symmetric tensor as a full 3×3 matrix.
#[inline]
pub fn to_matrix(s: &Sym3) -> [[f64; 3]; 3] {
    let mut a = [[0.0; 3]; 3];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, aij) in row.iter_mut().enumerate() {
            *aij = s[VOIGT[i][j]];
        }
    }
    a
}

/// Largest eigenvalue of a symmetric tensor (the largest principal stress of a stress,
/// tension positive), by the trigonometric solution of the characteristic cubic (Smith
/// 1961, "Eigenvalues of a symmetric 3 × 3 matrix", Commun. ACM 4(4):168): with
/// `s′ = dev s`, `J2 = ½ s′:s′`, `J3 = det s′`, the deviator's eigenvalues are
/// `2√(J2/3) cos(θ − 2πk/3)`, `cos 3θ = (J3/2)(3/J2)^{3/2}`, θ ∈ [0, π/3], so
///
/// ```text
/// λ_max = tr s / 3 + 2 √(J2/3) cos θ
/// ```
///
/// Closed form kept: nalgebra's iterative `symmetric_eigenvalues().max()` takes 1734
/// instructions a call against 352 (1830 against 312 ns) and differs in the last bits
/// (2.8e-15 of the scale at most; measured 2026-12-24 with `cargo bench -p
/// hvi-materials --features nalgebra-bench --bench tensor` and its callgrind mode, docs/bench/tensor.md).
#[inline]
pub fn largest_eigenvalue(s: &Sym3) -> f64 {
    lode_form(s).largest()
}

/// Eigenvalues (largest first) and unit eigenvectors of a symmetric tensor.
///
/// The eigenvalue that lies apart from the other two (λ₁ for θ ≤ π/6 in
/// [`largest_eigenvalue`]'s Lode form, λ₃ above) comes from the trigonometric solution,
/// where it is accurate to the rounding of the largest component, and its eigenvector
/// from the cross products of the rows of `s − λI` (`eigenvector`). The other two are
/// those of the 2 × 2 restriction of `s` to the plane normal to it, by one Jacobi
/// rotation: the trigonometric solution alone would split a repeated pair by about
/// √ε times the spread, and this way a repeated pair stays repeated to rounding.
///
/// Closed form kept: nalgebra's `SymmetricEigen` (sorted) takes 2464 instructions a
/// call against 1255 (2206 against 1244 ns) and differs in the last bits (values
/// 1.9e-15 of the scale at most; measured 2026-12-24 with `cargo bench -p hvi-materials --features nalgebra-bench
/// --bench tensor` and its callgrind mode, docs/bench/tensor.md).
pub fn principal_axes(s: &Sym3) -> ([f64; 3], [[f64; 3]; 3]) {
    axes_of(s, &lode_form(s))
}

/// [`principal_axes`] of `s` from its Lode form.
fn axes_of(s: &Sym3, form: &LodeForm) -> ([f64; 3], [[f64; 3]; 3]) {
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let largest_apart = form.theta <= std::f64::consts::FRAC_PI_6;
    let apart = if largest_apart {
        form.largest()
    } else {
        form.smallest()
    };
    let Some(e) = eigenvector(s, apart) else {
        // `s − λI` of rank below 2: `s` isotropic, or its spread lost in the rounding
        // of the mean.
        return ([form.mean; 3], identity);
    };
    // An orthonormal pair (u, v) normal to e, from the axis least aligned with e.
    let k = (0..3)
        .min_by(|&a, &b| e[a].abs().total_cmp(&e[b].abs()))
        .unwrap_or(0);
    let u = normalised(cross(e, identity[k]));
    let v = cross(e, u);
    let a = to_matrix(s);
    let quadratic = |x: [f64; 3], y: [f64; 3]| -> f64 {
        (0..3)
            .map(|i| x[i] * (0..3).map(|j| a[i][j] * y[j]).sum::<f64>())
            .sum()
    };
    let (suu, suv, svv) = (quadratic(u, u), quadratic(u, v), quadratic(v, v));
    let phi = 0.5 * (2.0 * suv).atan2(suu - svv);
    let (sin, cos) = phi.sin_cos();
    let p: [f64; 3] = std::array::from_fn(|i| cos * u[i] + sin * v[i]);
    let q: [f64; 3] = std::array::from_fn(|i| cos * v[i] - sin * u[i]);
    let centre = 0.5 * (suu + svv);
    let half = (0.5 * (suu - svv)).hypot(suv);
    if largest_apart {
        ([apart, centre + half, centre - half], [e, p, q])
    } else {
        ([centre + half, centre - half, apart], [p, q, e])
    }
}

/// The tensile part of a symmetric tensor, `s⁺ = Σ_{λₐ > 0} λₐ eₐ ⊗ eₐ` over its
/// eigenvalues λₐ and unit eigenvectors eₐ ([`principal_axes`]): the tensile principal
/// stresses that Monaghan's artificial stress opposes. A tensor with no tensile
/// eigenvalue gives 0 and one with three gives itself, without the eigenvectors.
///
/// Closed form kept: the same sum over nalgebra's `SymmetricEigen` takes 2343
/// instructions a call against 1449 (2041 against 1326 ns) and differs in the last bits
/// (2.3e-15 of the scale at most; measured 2026-12-24 with `cargo bench -p
/// hvi-materials --features nalgebra-bench --bench tensor` and its callgrind mode, docs/bench/tensor.md).
pub fn tension_part(s: &Sym3) -> Sym3 {
    let form = lode_form(s);
    if form.largest() <= 0.0 {
        return [0.0; 6];
    }
    if form.smallest() > 0.0 {
        return *s;
    }
    let (values, axes) = axes_of(s, &form);
    let mut t = [0.0; 6];
    for (&l, e) in values.iter().zip(&axes) {
        if l > 0.0 {
            t[0] += l * e[0] * e[0];
            t[1] += l * e[1] * e[1];
            t[2] += l * e[2] * e[2];
            t[3] += l * e[0] * e[1];
            t[4] += l * e[1] * e[2];
            t[5] += l * e[2] * e[0];
        }
    }
    t
}

fn cross(u: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

fn normalised(u: [f64; 3]) -> [f64; 3] {
    let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    u.map(|c| c / n)
}

/// A unit eigenvector of `s` for its simple eigenvalue `lambda`: the rows of `s − λI` span
/// the plane normal to it, so the largest of their three cross products points along
/// it (the rows are scaled to a largest component of 1 first, against overflow). `None`
/// when `s − λI` has rank below 2.
fn eigenvector(s: &Sym3, lambda: f64) -> Option<[f64; 3]> {
    let mut a = to_matrix(s);
    for (k, row) in a.iter_mut().enumerate() {
        row[k] -= lambda;
    }
    let largest = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(largest > 0.0 && largest.is_finite()) {
        return None;
    }
    for x in a.iter_mut().flatten() {
        *x /= largest;
    }
    let norm2 = |c: &[f64; 3]| c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    let best = [cross(a[0], a[1]), cross(a[0], a[2]), cross(a[1], a[2])]
        .into_iter()
        .max_by(|x, y| norm2(x).total_cmp(&norm2(y)))?;
    (norm2(&best) > 0.0).then(|| normalised(best))
}

/// A symmetric tensor as its mean and the deviator's eigenvalues in Lode form (see
/// [`largest_eigenvalue`]): `mean + radius cos(θ − 2πk/3)`; an isotropic tensor has
/// radius 0.
struct LodeForm {
    mean: f64,
    radius: f64,
    theta: f64,
}

impl LodeForm {
    #[inline]
    fn largest(&self) -> f64 {
        self.mean + self.radius * self.theta.cos()
    }

    #[inline]
    fn smallest(&self) -> f64 {
        self.mean + self.radius * (self.theta + 2.0 * std::f64::consts::FRAC_PI_3).cos()
    }
}

#[inline]
fn lode_form(s: &Sym3) -> LodeForm {
    let mean = trace(s) / 3.0;
    let d = deviator(s);
    let j2 = 0.5 * double_dot(&d, &d);
    if j2 <= 0.0 {
        return LodeForm {
            mean,
            radius: 0.0,
            theta: 0.0,
        };
    }
    let j3 = d[0] * (d[1] * d[2] - d[4] * d[4]) - d[3] * (d[3] * d[2] - d[4] * d[5])
        + d[5] * (d[3] * d[4] - d[1] * d[5]);
    let cos_3theta = (0.5 * j3 * (3.0 / j2).powf(1.5)).clamp(-1.0, 1.0);
    LodeForm {
        mean,
        radius: 2.0 * (j2 / 3.0).sqrt(),
        theta: cos_3theta.acos() / 3.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const S: Sym3 = [3.0, -1.0, 4.0, 1.5, -2.0, 0.5];

    /// The largest root of the characteristic cubic, found by bisection.
    fn largest_root(s: &Sym3) -> f64 {
        let a = to_matrix(s);
        let det = |l: f64| {
            let m = |i: usize, j: usize| a[i][j] - if i == j { l } else { 0.0 };
            m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
                - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
                + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0))
        };
        // Gershgorin: every eigenvalue lies below the largest row bound; det(A − λI) < 0
        // above the largest root.
        let mut hi = (0..3)
            .map(|i| {
                a[i][i]
                    + (0..3)
                        .filter(|&j| j != i)
                        .map(|j| a[i][j].abs())
                        .sum::<f64>()
            })
            .fold(f64::MIN, f64::max)
            + 1.0;
        let mut lo = hi - 1.0;
        while det(lo) < 0.0 {
            lo -= 2.0 * (hi - lo);
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if det(mid) < 0.0 { hi = mid } else { lo = mid }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn largest_eigenvalue_of_known_and_general_tensors() {
        // Diagonal, in any order; hydrostatic; pure shear τ (eigenvalues ±τ, 0); two
        // equal largest eigenvalues (cos 3θ = 1, the edge of acos's range).
        for (s, largest) in [
            ([-2.0, 5.0, 1.0, 0.0, 0.0, 0.0], 5.0),
            ([-3.0, -3.0, -3.0, 0.0, 0.0, 0.0], -3.0),
            ([0.0, 0.0, 0.0, 0.0, 0.0, 7.0], 7.0),
            ([4.0, 4.0, 1.0, 0.0, 0.0, 0.0], 4.0),
        ] {
            assert_relative_eq!(largest_eigenvalue(&s), largest, max_relative = 1e-14);
        }
        for s in [
            S,
            [1.0, 2.0, -1.0, 0.25, 3.0, -2.0],
            [1e9, -2e8, 3e8, 4e8, -1e8, 2e8],
        ] {
            let exact = largest_root(&s);
            assert_relative_eq!(largest_eigenvalue(&s), exact, max_relative = 1e-12);
        }
    }

    #[test]
    fn trace_and_deviator() {
        assert_eq!(trace(&S), 6.0);
        let d = deviator(&S);
        assert_eq!(d, [1.0, -3.0, 2.0, 1.5, -2.0, 0.5]);
        assert_eq!(trace(&d), 0.0);
    }

    #[test]
    fn double_dot_is_full_contraction() {
        let a = to_matrix(&S);
        let b = to_matrix(&[1.0, 2.0, -1.0, 0.25, 3.0, -2.0]);
        let full: f64 = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * b[i][j])
            .sum();
        assert_relative_eq!(
            double_dot(&S, &[1.0, 2.0, -1.0, 0.25, 3.0, -2.0]),
            full,
            max_relative = 1e-15
        );
    }

    #[test]
    fn von_mises_of_simple_states() {
        // Uniaxial σ: |σ|; hydrostatic: 0; pure shear τ: √3 τ.
        assert_relative_eq!(
            von_mises(&[-250e6, 0.0, 0.0, 0.0, 0.0, 0.0]),
            250e6,
            max_relative = 1e-15
        );
        assert_eq!(von_mises(&[7.0, 7.0, 7.0, 0.0, 0.0, 0.0]), 0.0);
        assert_relative_eq!(
            von_mises(&[0.0, 0.0, 0.0, 0.0, 0.0, 2.0]),
            2.0 * 3f64.sqrt(),
            max_relative = 1e-15
        );
        // Textbook formula with σ_ij components.
        let [xx, yy, zz, xy, yz, zx] = S;
        let vm = (0.5 * ((xx - yy).powi(2) + (yy - zz).powi(2) + (zz - xx).powi(2))
            + 3.0 * (xy * xy + yz * yz + zx * zx))
            .sqrt();
        assert_relative_eq!(von_mises(&S), vm, max_relative = 1e-15);
    }

    #[test]
    fn cauchy_adds_minus_pressure_on_diagonal() {
        let d = deviator(&S);
        let c = cauchy(&d, 5.0);
        assert_eq!(c, [-4.0, -8.0, -3.0, 1.5, -2.0, 0.5]);
        assert_eq!(trace(&c) / -3.0, 5.0);
    }

    #[test]
    fn spin_commutator_matches_matrix_product() {
        let l = [[0.3, -1.2, 0.7], [2.0, -0.1, 0.4], [-0.5, 1.1, 0.9]];
        let s = to_matrix(&S);
        let mut w = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                w[i][j] = 0.5 * (l[i][j] - l[j][i]);
            }
        }
        let r = spin_commutator(&l, &S);
        let rm = to_matrix(&r);
        for i in 0..3 {
            for j in 0..3 {
                let ws: f64 = (0..3).map(|k| w[i][k] * s[k][j]).sum();
                let sw: f64 = (0..3).map(|k| s[i][k] * w[k][j]).sum();
                assert_relative_eq!(rm[i][j], ws - sw, epsilon = 1e-14);
            }
        }
        assert!(trace(&r).abs() < 1e-14);
        // Orthogonal to S: a pure spin does not change S:S to first order.
        assert!(double_dot(&r, &S).abs() < 1e-13);
    }

    #[test]
    fn symmetric_part_of_velocity_gradient() {
        let l = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]];
        assert_eq!(symmetric_part(&l), [1.0, 5.0, 9.0, 3.0, 7.0, 5.0]);
    }

    fn matmul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
    }

    /// `Q diag(values) Qᵀ` with Q the rotation of the (not necessarily unit) quaternion `q`.
    fn rotated(values: [f64; 3], q: [f64; 4]) -> Sym3 {
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        let [w, x, y, z] = q.map(|c| c / n);
        let r = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        let d = [
            [values[0], 0.0, 0.0],
            [0.0, values[1], 0.0],
            [0.0, 0.0, values[2]],
        ];
        let rt: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
        let m = matmul(&matmul(&r, &d), &rt);
        [m[0][0], m[1][1], m[2][2], m[0][1], m[1][2], m[2][0]]
    }

    /// The three eigenvalues, largest first, reproduce the invariants tr s, the sum of
    /// the principal minors and det s.
    #[test]
    fn principal_values_are_ordered_and_reproduce_the_invariants() {
        for s in [
            S,
            [1.0, 2.0, -1.0, 0.25, 3.0, -2.0],
            [1e9, -2e8, 3e8, 4e8, -1e8, 2e8],
            [4.0, 4.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 7.0],
        ] {
            let [l1, l2, l3] = principal_axes(&s).0;
            assert!(l1 >= l2 && l2 >= l3, "{s:?}: {l1} {l2} {l3}");
            assert_relative_eq!(l1, largest_eigenvalue(&s), max_relative = 1e-14);
            assert_is_eigen_decomposition(&s);
            let a = to_matrix(&s);
            let minors = (a[0][0] * a[1][1] - a[0][1] * a[0][1])
                + (a[1][1] * a[2][2] - a[1][2] * a[1][2])
                + (a[0][0] * a[2][2] - a[0][2] * a[0][2]);
            let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[1][2])
                - a[0][1] * (a[0][1] * a[2][2] - a[1][2] * a[0][2])
                + a[0][2] * (a[0][1] * a[1][2] - a[1][1] * a[0][2]);
            let scale = l1.abs().max(l3.abs());
            assert_relative_eq!(l1 + l2 + l3, trace(&s), epsilon = 1e-14 * scale);
            assert_relative_eq!(
                l1 * l2 + l2 * l3 + l3 * l1,
                minors,
                epsilon = 1e-14 * scale * scale
            );
            assert_relative_eq!(l1 * l2 * l3, det, epsilon = 1e-14 * scale.powi(3));
        }
    }

    #[test]
    fn tension_part_of_known_tensors() {
        for (s, tension) in [
            // None, all and some of the principal values tensile, in any order.
            ([-2.0, -5.0, -1.0, 0.0, 0.0, 0.0], [0.0; 6]),
            (
                [2.0, 5.0, 1.0, 0.0, 0.0, 0.0],
                [2.0, 5.0, 1.0, 0.0, 0.0, 0.0],
            ),
            (
                [-2.0, 5.0, 1.0, 0.0, 0.0, 0.0],
                [0.0, 5.0, 1.0, 0.0, 0.0, 0.0],
            ),
            (
                [-2.0, 5.0, -1.0, 0.0, 0.0, 0.0],
                [0.0, 5.0, 0.0, 0.0, 0.0, 0.0],
            ),
            // Repeated values on either side of zero.
            (
                [4.0, 4.0, -1.0, 0.0, 0.0, 0.0],
                [4.0, 4.0, 0.0, 0.0, 0.0, 0.0],
            ),
            (
                [-1.0, 3.0, -1.0, 0.0, 0.0, 0.0],
                [0.0, 3.0, 0.0, 0.0, 0.0, 0.0],
            ),
            // Pure shear τ in the zx plane: principal values ±τ along (x ± z)/√2.
            (
                [0.0, 0.0, 0.0, 0.0, 0.0, 2.0],
                [1.0, 0.0, 1.0, 0.0, 0.0, 1.0],
            ),
        ] {
            let got = tension_part(&s);
            for c in 0..6 {
                assert_relative_eq!(got[c], tension[c], epsilon = 1e-14);
            }
        }
    }

    /// The axes reproduce s as Σ λₐ eₐ ⊗ eₐ and are orthonormal, to the rounding of the
    /// largest principal value.
    fn assert_is_eigen_decomposition(s: &Sym3) {
        let (values, axes) = principal_axes(s);
        let scale = values[0].abs().max(values[2].abs());
        assert!(values[0] >= values[1] - 1e-14 * scale && values[1] >= values[2] - 1e-14 * scale);
        let a = to_matrix(s);
        for i in 0..3 {
            for j in 0..3 {
                let sum: f64 = (0..3).map(|k| values[k] * axes[k][i] * axes[k][j]).sum();
                assert!(
                    (sum - a[i][j]).abs() <= 1e-13 * scale,
                    "{s:?}: ({i}, {j}) {sum}"
                );
                let dot: f64 = (0..3).map(|k| axes[i][k] * axes[j][k]).sum();
                let unit = if i == j { 1.0 } else { 0.0 };
                assert!((dot - unit).abs() <= 1e-14, "{s:?}: axes {axes:?}");
            }
        }
    }

    /// The tensile part t of s is the unique positive semi-definite tensor with s − t
    /// negative semi-definite and t (s − t) = 0; it is checked on those three properties,
    /// to the rounding of the largest principal value.
    fn assert_is_tension_part(s: &Sym3) {
        assert_is_eigen_decomposition(s);
        let t = tension_part(s);
        let c: Sym3 = std::array::from_fn(|k| s[k] - t[k]);
        let [l1, _, l3] = principal_axes(s).0;
        let scale = l1.abs().max(l3.abs());
        let tol = 1e-13 * scale;
        assert!(principal_axes(&t).0[2] >= -tol, "{s:?}: tensile part {t:?}");
        assert!(principal_axes(&c).0[0] <= tol, "{s:?}: remainder {c:?}");
        let product = matmul(&to_matrix(&t), &to_matrix(&c));
        for x in product.iter().flatten() {
            assert!(x.abs() <= tol * scale, "{s:?}: t (s − t) = {product:?}");
        }
    }

    proptest::proptest! {
        #[test]
        fn tension_part_of_general_tensors(s in proptest::array::uniform6(-1e9f64..1e9)) {
            assert_is_tension_part(&s);
        }

        /// Repeated and nearly repeated principal values in any orientation.
        #[test]
        fn tension_part_with_repeated_principal_values(
            a in -1e9f64..1e9,
            b in -1e9f64..1e9,
            split in proptest::prop_oneof![proptest::strategy::Just(0.0), -1e-6f64..1e-6],
            q in proptest::array::uniform4(-1.0f64..1.0),
        ) {
            proptest::prop_assume!(q.iter().map(|x| x * x).sum::<f64>() > 1e-3);
            assert_is_tension_part(&rotated([a, a * (1.0 + split), b], q));
            assert_is_tension_part(&rotated([a, b, b * (1.0 + split)], q));
        }
    }
}
