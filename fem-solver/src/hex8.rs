//! The 8-node hexahedron with one-point (mean-strain) integration and the
//! Flanagan–Belytschko hourglass base vectors.
//!
//! Node order (LS-DYNA, Gmsh): nodes 1–4 on the face ζ = −1 counter-clockwise seen from
//! +ζ, nodes 5–8 above them on ζ = +1. Natural coordinates of node I are
//! (ξ_I, η_I, ζ_I) ∈ {−1, 1}³ ([`NATURAL`]); the trilinear shape functions are
//! N_I = ⅛ (1 + ξ ξ_I)(1 + η η_I)(1 + ζ ζ_I).
//!
//! The mean-strain gradient operator (Flanagan & Belytschko 1981, "A uniform strain
//! hexahedron and quadrilateral with orthogonal hourglass control", IJNME 17, eqs. 14
//! and 79) is B_iI = ∫_V ∂N_I/∂x_i dV = ∂V/∂x_iI (m²), evaluated in closed form; the
//! element volume is V = Σ_I x_I B_xI, and Σ_I B_iI x_jI = V δ_ij exactly, so the
//! one-point velocity gradient L_ij = (1/V) Σ_I v_iI B_jI reproduces any linear field.

/// Natural coordinates (ξ_I, η_I, ζ_I) of the eight nodes.
pub const NATURAL: [[f64; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// Hourglass base vectors Γ_α (Flanagan & Belytschko 1981, eq. 48): ηζ, ζξ, ξη, ξηζ at
/// the nodes. They are orthogonal to each other and to the linear fields on the
/// reference cube.
pub const GAMMA: [[f64; 8]; 4] = [
    [1.0, 1.0, -1.0, -1.0, -1.0, -1.0, 1.0, 1.0],
    [1.0, -1.0, -1.0, 1.0, -1.0, 1.0, 1.0, -1.0],
    [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0, 1.0, 1.0, -1.0, 1.0, -1.0],
];

/// The six faces, each with outward normal by the right-hand rule (LS-DYNA segment
/// convention): ζ = −1, ζ = +1, η = −1, ξ = +1, η = +1, ξ = −1.
pub const FACES: [[usize; 4]; 6] = [
    [0, 3, 2, 1],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [1, 2, 6, 5],
    [2, 3, 7, 6],
    [3, 0, 4, 7],
];

/// Trilinear shape functions N_I(ξ, η, ζ) (–).
pub fn shape_functions(xi: [f64; 3]) -> [f64; 8] {
    let mut n = [0.0; 8];
    for (ni, c) in n.iter_mut().zip(NATURAL) {
        *ni = 0.125 * (1.0 + xi[0] * c[0]) * (1.0 + xi[1] * c[1]) * (1.0 + xi[2] * c[2]);
    }
    n
}

/// Natural derivatives ∂N_I/∂(ξ, η, ζ) at `xi`.
pub fn shape_derivatives(xi: [f64; 3]) -> [[f64; 3]; 8] {
    let mut d = [[0.0; 3]; 8];
    for (di, c) in d.iter_mut().zip(NATURAL) {
        let a = 1.0 + xi[0] * c[0];
        let b = 1.0 + xi[1] * c[1];
        let g = 1.0 + xi[2] * c[2];
        *di = [
            0.125 * c[0] * b * g,
            0.125 * a * c[1] * g,
            0.125 * a * b * c[2],
        ];
    }
    d
}

/// Jacobian determinant det(∂x/∂ξ) at natural point `xi` (m³ per unit natural volume).
pub fn jacobian_determinant(x: &[[f64; 3]; 8], xi: [f64; 3]) -> f64 {
    let d = shape_derivatives(xi);
    let mut j = [[0.0; 3]; 3];
    for (xi_node, di) in x.iter().zip(d) {
        for r in 0..3 {
            for c in 0..3 {
                j[r][c] += xi_node[r] * di[c];
            }
        }
    }
    j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
        - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
        + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0])
}

/// Smallest corner Jacobian determinant over the eight nodes, scaled by 8/V0 where V0 is
/// the Jacobian at the centre (–): 1 for a parallelepiped, ≤ 0 for an inverted or
/// degenerate element.
pub fn corner_quality(x: &[[f64; 3]; 8]) -> f64 {
    let centre = jacobian_determinant(x, [0.0; 3]);
    let min = NATURAL
        .iter()
        .map(|&c| jacobian_determinant(x, c))
        .fold(f64::INFINITY, f64::min);
    if centre > 0.0 { min / centre } else { -1.0 }
}

/// Node permutation of Flanagan & Belytschko (1981), table 1: row I lists the nodes that
/// play the roles of 1…8 in the closed form of B_x1 when B_xI is wanted.
const PERM: [[usize; 8]; 8] = [
    [0, 1, 2, 3, 4, 5, 6, 7],
    [1, 2, 3, 0, 5, 6, 7, 4],
    [2, 3, 0, 1, 6, 7, 4, 5],
    [3, 0, 1, 2, 7, 4, 5, 6],
    [4, 7, 6, 5, 0, 3, 2, 1],
    [5, 4, 7, 6, 1, 0, 3, 2],
    [6, 5, 4, 7, 2, 1, 0, 3],
    [7, 6, 5, 4, 3, 2, 1, 0],
];

/// One component of the B vectors, Flanagan & Belytschko (1981) eq. 79:
/// B_x1 = (1/12)[y2((z6−z3)−(z4−z5)) + y3(z2−z4) + y4((z3−z8)−(z5−z2))
///        + y5((z8−z6)−(z2−z4)) + y6(z5−z2) + y8(z4−z5)], the other nodes by [`PERM`];
/// B_y from (z, x) and B_z from (x, y) in place of (y, z).
#[inline(always)]
fn b_component(y: &[f64; 8], z: &[f64; 8], out: &mut [f64; 8]) {
    // The operands are first permuted into arrays over the output node, so that the
    // arithmetic runs lane-wise over the eight nodes (packed SIMD) with the same
    // operations in the same order as the scalar formula.
    let pick = |c: &[f64; 8], r: usize| -> [f64; 8] { std::array::from_fn(|i| c[PERM[i][r]]) };
    let (y2, y3, y4, y5, y6, y8) = (
        pick(y, 1),
        pick(y, 2),
        pick(y, 3),
        pick(y, 4),
        pick(y, 5),
        pick(y, 7),
    );
    let (z2, z3, z4, z5, z6, z8) = (
        pick(z, 1),
        pick(z, 2),
        pick(z, 3),
        pick(z, 4),
        pick(z, 5),
        pick(z, 7),
    );
    for i in 0..8 {
        out[i] = (y2[i] * ((z6[i] - z3[i]) - (z4[i] - z5[i]))
            + y3[i] * (z2[i] - z4[i])
            + y4[i] * ((z3[i] - z8[i]) - (z5[i] - z2[i]))
            + y5[i] * ((z8[i] - z6[i]) - (z2[i] - z4[i]))
            + y6[i] * (z5[i] - z2[i])
            + y8[i] * (z4[i] - z5[i]))
            * (1.0 / 12.0);
    }
}

/// Mean-strain gradient operator `b[i][I]` = B_iI (m²) and volume V (m³) of one element
/// with node coordinates split by component (`xyz[i][I]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gradient {
    /// B_iI (m²): component i (x, y, z) of node I's gradient vector, ∂V/∂x_iI.
    pub b: [[f64; 8]; 3],
    /// Element volume V (m³), V = Σ_I x_I B_xI.
    pub volume: f64,
}

impl Gradient {
    /// Closed-form B (Flanagan & Belytschko 1981, eq. 79) and V = Σ_I x_I B_xI.
    #[inline(always)]
    pub fn new(xyz: &[[f64; 8]; 3]) -> Self {
        let mut b = [[0.0; 8]; 3];
        b_component(&xyz[1], &xyz[2], &mut b[0]);
        b_component(&xyz[2], &xyz[0], &mut b[1]);
        b_component(&xyz[0], &xyz[1], &mut b[2]);
        let volume = (0..8).map(|i| xyz[0][i] * b[0][i]).sum();
        Self { b, volume }
    }

    /// Velocity gradient L_ij = (1/V) Σ_I v_iI B_jI (1/s) for nodal velocities
    /// `v[i][I]` (m/s).
    #[inline(always)]
    pub fn velocity_gradient(&self, v: &[[f64; 8]; 3]) -> [[f64; 3]; 3] {
        let inv = 1.0 / self.volume;
        let mut l = [[0.0; 3]; 3];
        for (li, vi) in l.iter_mut().zip(v) {
            for (lij, bj) in li.iter_mut().zip(&self.b) {
                let mut s = 0.0;
                for k in 0..8 {
                    s += vi[k] * bj[k];
                }
                *lij = s * inv;
            }
        }
        l
    }

    /// Σ_jI B_jI B_jI (m⁴), the measure of element size in the hourglass stiffness.
    #[inline]
    pub fn b_squared(&self) -> f64 {
        self.b.iter().flatten().map(|v| v * v).sum()
    }

    /// Flanagan–Belytschko hourglass shape vectors (1981, eq. 51):
    /// γ_αI = Γ_αI − (1/V) B_iI Σ_J Γ_αJ x_iJ, orthogonal to every linear velocity field,
    /// so they pick up only the hourglass part of the motion.
    #[inline(always)]
    pub fn hourglass_vectors(&self, xyz: &[[f64; 8]; 3]) -> [[f64; 8]; 4] {
        let inv = 1.0 / self.volume;
        let mut g = [[0.0; 8]; 4];
        for (ga, gamma) in g.iter_mut().zip(&GAMMA) {
            let mut proj = [0.0; 3];
            for (p, xi) in proj.iter_mut().zip(xyz) {
                let mut s = 0.0;
                for k in 0..8 {
                    s += gamma[k] * xi[k];
                }
                *p = s * inv;
            }
            for k in 0..8 {
                ga[k] = gamma[k]
                    - proj[0] * self.b[0][k]
                    - proj[1] * self.b[1][k]
                    - proj[2] * self.b[2][k];
            }
        }
        g
    }
}

/// Hourglass mode rates q̇_iα = Σ_I v_iI γ_αI (m/s) of the nodal velocities `v[i][I]`
/// (m/s) on the hourglass shape vectors `gamma[α][I]` ([`Gradient::hourglass_vectors`])
/// (Flanagan & Belytschko 1981): zero for every linear velocity field.
#[inline(always)]
pub fn hourglass_rates(gamma: &[[f64; 8]; 4], v: &[[f64; 8]; 3]) -> [[f64; 4]; 3] {
    let mut qdot = [[0.0; 4]; 3];
    for i in 0..3 {
        for al in 0..4 {
            let mut s = 0.0;
            for a in 0..8 {
                s += v[i][a] * gamma[al][a];
            }
            qdot[i][al] = s;
        }
    }
    qdot
}

/// The Flanagan–Belytschko hourglass force: adds
///
/// f_iI ← f_iI − Σ_α Q_iα γ_αI
///
/// to the nodal forces `force[I][i]` (N), for the generalised hourglass stresses
/// `q[i][α]` = Q_iα (N, conjugate to the mode rates q̇_iα of
/// [`hourglass_rates`]) and the hourglass shape vectors `gamma[α][I]` = γ_αI
/// ([`Gradient::hourglass_vectors`]). Because γ_α is orthogonal to every linear
/// velocity field, the force does work only on the hourglass modes, Σ_iα Q_iα q̇_iα, and
/// leaves the mean-strain element's constant-strain response alone.
///
/// Q resists the modes either viscously, Q_iα = (κ/4) ρ c V^{2/3} q̇_iα, or as a
/// stiffness, Q_iα^{n+1} = Q_iα^n + κ ρc² (B:B)/(8V) Δt q̇_iα (eq. 56 with λ + 2μ → ρc²),
/// κ the hourglass coefficient; the element update applies the form the case names in
/// `fem.hourglass`.
///
/// Source: D. P. Flanagan and T. Belytschko (1981), "A uniform strain hexahedron and
/// quadrilateral with orthogonal hourglass control", Int. J. Numer. Meth. Eng. 17,
/// 679–706.
#[inline(always)]
pub fn add_hourglass_forces(q: &[[f64; 4]; 3], gamma: &[[f64; 8]; 4], force: &mut [[f64; 3]; 8]) {
    for (a, fa) in force.iter_mut().enumerate() {
        for i in 0..3 {
            fa[i] -= q[i][0] * gamma[0][a]
                + q[i][1] * gamma[1][a]
                + q[i][2] * gamma[2][a]
                + q[i][3] * gamma[3][a];
        }
    }
}

/// Characteristic length L_e = V / A_max (m) for the CFL step (LS-DYNA theory manual,
/// "Time step control", solid elements), A_max the largest face area (each face's area is
/// half the norm of its diagonals' cross product, exact for plane faces).
#[inline]
pub fn characteristic_length(xyz: &[[f64; 8]; 3], volume: f64) -> f64 {
    let mut a_max: f64 = 0.0;
    for f in FACES {
        let d1 = [
            xyz[0][f[2]] - xyz[0][f[0]],
            xyz[1][f[2]] - xyz[1][f[0]],
            xyz[2][f[2]] - xyz[2][f[0]],
        ];
        let d2 = [
            xyz[0][f[3]] - xyz[0][f[1]],
            xyz[1][f[3]] - xyz[1][f[1]],
            xyz[2][f[3]] - xyz[2][f[1]],
        ];
        let c = [
            d1[1] * d2[2] - d1[2] * d2[1],
            d1[2] * d2[0] - d1[0] * d2[2],
            d1[0] * d2[1] - d1[1] * d2[0],
        ];
        let a2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        a_max = a_max.max(a2);
    }
    volume / (0.5 * a_max.sqrt())
}

/// Splits node coordinates `[[x, y, z]; 8]` into component rows `[[x; 8], [y; 8], [z; 8]]`.
#[inline]
pub fn by_component(x: &[[f64; 3]; 8]) -> [[f64; 8]; 3] {
    let mut out = [[0.0; 8]; 3];
    for (k, p) in x.iter().enumerate() {
        for i in 0..3 {
            out[i][k] = p[i];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Unit cube with node 1 at the origin.
    fn cube(h: f64) -> [[f64; 3]; 8] {
        NATURAL.map(|c| {
            [
                0.5 * h * (c[0] + 1.0),
                0.5 * h * (c[1] + 1.0),
                0.5 * h * (c[2] + 1.0),
            ]
        })
    }

    /// A distorted but valid element: the cube with every node moved by up to `amp`.
    fn distorted(offsets: &[f64]) -> [[f64; 3]; 8] {
        let mut x = cube(1.0);
        for (k, p) in x.iter_mut().enumerate() {
            for i in 0..3 {
                p[i] += offsets[3 * k + i];
            }
        }
        x
    }

    /// B_iI = ∫ ∂N_I/∂x_i dV by 2×2×2 Gauss quadrature, exact for the trilinear map
    /// (the integrand det J · ∂N/∂x is a cofactor polynomial of degree ≤ 2 per variable).
    fn b_by_quadrature(x: &[[f64; 3]; 8]) -> ([[f64; 8]; 3], f64) {
        let g = 1.0 / 3f64.sqrt();
        let mut b = [[0.0; 8]; 3];
        let mut vol = 0.0;
        for &p in &NATURAL {
            let xi = [p[0] * g, p[1] * g, p[2] * g];
            let d = shape_derivatives(xi);
            let mut j = [[0.0; 3]; 3];
            for (xn, dn) in x.iter().zip(&d) {
                for r in 0..3 {
                    for c in 0..3 {
                        j[r][c] += xn[r] * dn[c];
                    }
                }
            }
            // Cofactor matrix C with (det J) J⁻ᵀ = C.
            let cof = [
                [
                    j[1][1] * j[2][2] - j[1][2] * j[2][1],
                    j[1][2] * j[2][0] - j[1][0] * j[2][2],
                    j[1][0] * j[2][1] - j[1][1] * j[2][0],
                ],
                [
                    j[0][2] * j[2][1] - j[0][1] * j[2][2],
                    j[0][0] * j[2][2] - j[0][2] * j[2][0],
                    j[0][1] * j[2][0] - j[0][0] * j[2][1],
                ],
                [
                    j[0][1] * j[1][2] - j[0][2] * j[1][1],
                    j[0][2] * j[1][0] - j[0][0] * j[1][2],
                    j[0][0] * j[1][1] - j[0][1] * j[1][0],
                ],
            ];
            let det = j[0][0] * cof[0][0] + j[0][1] * cof[0][1] + j[0][2] * cof[0][2];
            vol += det;
            for (k, dn) in d.iter().enumerate() {
                for i in 0..3 {
                    // ∂N/∂x_i det J = Σ_c C_ic ∂N/∂ξ_c.
                    b[i][k] += cof[i][0] * dn[0] + cof[i][1] * dn[1] + cof[i][2] * dn[2];
                }
            }
        }
        (b, vol)
    }

    #[test]
    fn cube_b_vectors_are_quarter_face_areas() {
        let grad = Gradient::new(&by_component(&cube(2.0)));
        assert!((grad.volume - 8.0).abs() < 1e-14);
        for k in 0..8 {
            for i in 0..3 {
                assert!(
                    (grad.b[i][k] - NATURAL[k][i]).abs() < 1e-14,
                    "B[{i}][{k}] = {}",
                    grad.b[i][k]
                );
            }
        }
    }

    #[test]
    fn characteristic_length_of_a_brick_is_its_thinnest_side() {
        let mut x = cube(1.0);
        for p in &mut x {
            p[2] *= 0.25;
        }
        let xyz = by_component(&x);
        let l = characteristic_length(&xyz, Gradient::new(&xyz).volume);
        assert!((l - 0.25).abs() < 1e-14);
    }

    proptest! {
        #[test]
        fn shape_functions_partition_unity_and_reproduce_linear_fields(
            xi in prop::array::uniform3(-1.0f64..1.0),
            offs in prop::collection::vec(-0.15f64..0.15, 24),
            a in prop::array::uniform4(-10.0f64..10.0),
        ) {
            let n = shape_functions(xi);
            let sum: f64 = n.iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-14);
            let d = shape_derivatives(xi);
            for c in 0..3 {
                let s: f64 = d.iter().map(|di| di[c]).sum();
                prop_assert!(s.abs() < 1e-14);
            }
            // A linear field f = a0 + a1 x + a2 y + a3 z interpolates exactly.
            let x = distorted(&offs);
            let f = |p: [f64; 3]| a[0] + a[1] * p[0] + a[2] * p[1] + a[3] * p[2];
            let mut point = [0.0; 3];
            let mut fi = 0.0;
            for (k, p) in x.iter().enumerate() {
                for i in 0..3 {
                    point[i] += n[k] * p[i];
                }
                fi += n[k] * f(*p);
            }
            prop_assert!((fi - f(point)).abs() < 1e-12);
        }

        #[test]
        fn closed_form_b_equals_exact_integral(offs in prop::collection::vec(-0.2f64..0.2, 24)) {
            let x = distorted(&offs);
            let grad = Gradient::new(&by_component(&x));
            let (bq, vq) = b_by_quadrature(&x);
            prop_assert!((grad.volume - vq).abs() < 1e-13);
            for i in 0..3 {
                for k in 0..8 {
                    prop_assert!((grad.b[i][k] - bq[i][k]).abs() < 1e-13, "B[{}][{}] {} vs {}", i, k, grad.b[i][k], bq[i][k]);
                }
            }
        }

        #[test]
        fn velocity_gradient_of_a_linear_field_is_exact(
            offs in prop::collection::vec(-0.2f64..0.2, 24),
            g in prop::array::uniform9(-5.0f64..5.0),
            v0 in prop::array::uniform3(-5.0f64..5.0),
        ) {
            let x = distorted(&offs);
            let xyz = by_component(&x);
            let grad = Gradient::new(&xyz);
            let mut v = [[0.0; 8]; 3];
            for k in 0..8 {
                for i in 0..3 {
                    v[i][k] = v0[i] + (0..3).map(|j| g[3 * i + j] * x[k][j]).sum::<f64>();
                }
            }
            let l = grad.velocity_gradient(&v);
            for i in 0..3 {
                for j in 0..3 {
                    prop_assert!((l[i][j] - g[3 * i + j]).abs() < 1e-12);
                }
            }
            // γ is blind to linear fields.
            for gamma in grad.hourglass_vectors(&xyz) {
                for vi in &v {
                    let q: f64 = (0..8).map(|k| vi[k] * gamma[k]).sum();
                    prop_assert!(q.abs() < 1e-11);
                }
            }
        }
    }

    #[test]
    fn inverted_element_has_negative_quality() {
        let mut x = cube(1.0);
        x.swap(0, 4);
        x.swap(1, 5);
        x.swap(2, 6);
        x.swap(3, 7);
        assert!(corner_quality(&x) < 0.0);
        assert!((corner_quality(&cube(1.0)) - 1.0).abs() < 1e-14);
    }
}
