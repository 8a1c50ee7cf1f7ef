//! Bilinear quadrilateral faces: shape functions, closest-point projection, normals,
//! and a bucket grid to find the faces near a point.
use std::collections::HashMap;

pub type Vec3 = [f64; 3];

pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// Corner parametric coordinates (ξ, η) of the bilinear quad, counter-clockwise.
const CORNERS: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

/// Bilinear shape functions Nₐ(ξ, η) = ¼(1 + ξₐξ)(1 + ηₐη); they sum to one.
pub fn shape(xi: f64, eta: f64) -> [f64; 4] {
    CORNERS.map(|[a, b]| 0.25 * (1.0 + a * xi) * (1.0 + b * eta))
}

/// The point x(ξ, η) = Σ Nₐ xₐ and its tangents ∂x/∂ξ, ∂x/∂η.
fn evaluate(x: &[Vec3; 4], xi: f64, eta: f64) -> (Vec3, Vec3, Vec3) {
    let n = shape(xi, eta);
    let mut p = [0.0; 3];
    let mut t1 = [0.0; 3];
    let mut t2 = [0.0; 3];
    for (a, [ca, cb]) in CORNERS.iter().enumerate() {
        let d_xi = 0.25 * ca * (1.0 + cb * eta);
        let d_eta = 0.25 * cb * (1.0 + ca * xi);
        for k in 0..3 {
            p[k] += n[a] * x[a][k];
            t1[k] += d_xi * x[a][k];
            t2[k] += d_eta * x[a][k];
        }
    }
    (p, t1, t2)
}

/// Closest point of a face to a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    pub xi: f64,
    pub eta: f64,
    /// The closest point on the face.
    pub point: Vec3,
    /// Unit outward normal at that point (right-hand rule on the corner order).
    pub normal: Vec3,
    /// Distance from the point to the face (m).
    pub distance: f64,
}

/// Closest point of the bilinear face with corners `x` to `p`: Gauss–Newton on
/// |x(ξ, η) − p|² with (ξ, η) clamped to the face; exact in one step on a
/// parallelogram, a few steps on a warped face.
pub fn project(x: &[Vec3; 4], p: Vec3) -> Projection {
    let (mut xi, mut eta) = (0.0_f64, 0.0_f64);
    for _ in 0..12 {
        let (q, t1, t2) = evaluate(x, xi, eta);
        let r = sub(q, p);
        let (a, b, c) = (dot(t1, t1), dot(t1, t2), dot(t2, t2));
        let det = a * c - b * b;
        if det <= 0.0 {
            break;
        }
        let (g1, g2) = (dot(r, t1), dot(r, t2));
        let d_xi = -(c * g1 - b * g2) / det;
        let d_eta = -(a * g2 - b * g1) / det;
        let (new_xi, new_eta) = ((xi + d_xi).clamp(-1.0, 1.0), (eta + d_eta).clamp(-1.0, 1.0));
        let moved = (new_xi - xi).abs() + (new_eta - eta).abs();
        xi = new_xi;
        eta = new_eta;
        if moved < 1e-14 {
            break;
        }
    }
    let (q, t1, t2) = evaluate(x, xi, eta);
    let n = cross(t1, t2);
    let len = norm(n);
    let normal = if len > 0.0 {
        n.map(|c| c / len)
    } else {
        [0.0; 3]
    };
    Projection {
        xi,
        eta,
        point: q,
        normal,
        distance: norm(sub(p, q)),
    }
}

/// Area of the face (m²), by 2 × 2 Gauss quadrature of |∂x/∂ξ × ∂x/∂η|.
pub fn area(x: &[Vec3; 4]) -> f64 {
    let g = 1.0 / 3.0_f64.sqrt();
    [[-g, -g], [g, -g], [g, g], [-g, g]]
        .iter()
        .map(|&[xi, eta]| {
            let (_, t1, t2) = evaluate(x, xi, eta);
            norm(cross(t1, t2))
        })
        .sum()
}

/// Faces bucketed by the cells their bounding boxes (grown by a margin) touch.
#[derive(Debug, Default)]
pub struct FaceGrid {
    cell: f64,
    buckets: HashMap<[i64; 3], Vec<u32>>,
}

impl FaceGrid {
    /// Buckets `faces` (corner positions) in cells of at least `margin` so that a
    /// query returns every face within `margin` of the point.
    pub fn new(faces: &[[Vec3; 4]], margin: f64) -> Self {
        let size = faces
            .iter()
            .map(|f| {
                (0..3)
                    .map(|k| {
                        let (lo, hi) = f
                            .iter()
                            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| {
                                (l.min(c[k]), h.max(c[k]))
                            });
                        hi - lo
                    })
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        let cell = size.max(margin).max(f64::MIN_POSITIVE);
        let mut buckets: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for (i, f) in faces.iter().enumerate() {
            let mut lo = [i64::MAX; 3];
            let mut hi = [i64::MIN; 3];
            for c in f {
                for k in 0..3 {
                    lo[k] = lo[k].min(((c[k] - margin) / cell).floor() as i64);
                    hi[k] = hi[k].max(((c[k] + margin) / cell).floor() as i64);
                }
            }
            for a in lo[0]..=hi[0] {
                for b in lo[1]..=hi[1] {
                    for c in lo[2]..=hi[2] {
                        buckets.entry([a, b, c]).or_default().push(i as u32);
                    }
                }
            }
        }
        Self { cell, buckets }
    }

    /// Faces whose grown bounding box may contain `p`, ascending.
    pub fn near(&self, p: Vec3) -> &[u32] {
        let key = p.map(|c| (c / self.cell).floor() as i64);
        self.buckets.get(&key).map_or(&[], Vec::as_slice)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [Vec3; 4] = [
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 2.0, 0.0],
        [0.0, 2.0, 0.0],
    ];

    #[test]
    fn shape_functions_are_a_partition_of_unity_and_interpolate_corners() {
        for (xi, eta) in [(0.3, -0.7), (-1.0, 1.0), (0.0, 0.0)] {
            let n = shape(xi, eta);
            assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        }
        for (a, [xi, eta]) in CORNERS.iter().enumerate() {
            let n = shape(*xi, *eta);
            assert_eq!(n[a], 1.0);
        }
    }

    #[test]
    fn projection_onto_a_square_is_exact() {
        let p = project(&SQUARE, [0.5, 1.5, 0.3]);
        assert!((p.xi - -0.5).abs() < 1e-14 && (p.eta - 0.5).abs() < 1e-14);
        assert!((p.distance - 0.3).abs() < 1e-14);
        assert_eq!(p.normal, [0.0, 0.0, 1.0]);
        // Outside the face: the closest point is on its edge.
        let p = project(&SQUARE, [3.0, 1.0, 0.0]);
        assert!((p.xi - 1.0).abs() < 1e-14 && (p.distance - 1.0).abs() < 1e-14);
    }

    #[test]
    fn area_of_a_square_and_grid_lookup() {
        assert!((area(&SQUARE) - 4.0).abs() < 1e-14);
        let grid = FaceGrid::new(&[SQUARE], 0.1);
        assert_eq!(grid.near([1.0, 1.0, 0.05]), &[0]);
        assert!(grid.near([10.0, 1.0, 0.0]).is_empty());
    }
}
