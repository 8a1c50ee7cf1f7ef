//! Bilinear quadrilateral faces: shape functions, closest-point projection, normals,
//! and a bucket grid to find the faces near a point.
/// A 3-vector in the global frame (m, m/s or N, as the caller's quantity).
pub type Vec3 = [f64; 3];

/// a − b.
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// Scalar product a·b.
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// Cross product a × b (right-handed).
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// Euclidean length |a|.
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
    /// Parametric coordinate ξ ∈ [−1, 1] of the closest point (from corner 0 towards corner 1).
    pub xi: f64,
    /// Parametric coordinate η ∈ [−1, 1] of the closest point (from corner 0 towards corner 3).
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

/// Faces bucketed by the cells their bounding boxes (grown by a margin) touch, on a
/// dense grid over the faces' grown bounding box (each cell's faces contiguous, in
/// ascending order): a query is one index computation, a point outside the box is
/// rejected at once, and building it is two passes over the faces.
#[derive(Debug, Default)]
pub struct FaceGrid {
    cell: f64,
    origin: Vec3,
    /// A cell beyond the grid's far corner: a point past it is outside without a
    /// division (most candidates are, in most grids).
    beyond: Vec3,
    dims: [usize; 3],
    /// Start of each cell's faces in `faces`; one more entry than cells.
    starts: Vec<u32>,
    faces: Vec<u32>,
}

/// Cells the grid may hold per face (and at least `MIN_CELLS`): faces spread far apart
/// get coarser cells, which still return every face within the margin, rather than an
/// array that grows with the spread.
const CELLS_PER_FACE: usize = 8;
const MIN_CELLS: usize = 1 << 16;

/// The first and last cell of a face's grown bounding box along each axis.
type CellRange = ([usize; 3], [usize; 3]);

impl FaceGrid {
    /// Buckets `faces` (corner positions) in cells of at least `margin` so that a
    /// query returns every face within `margin` of the point. Faces with a non-finite
    /// corner are left out: no finite point is near them.
    pub fn new(faces: &[[Vec3; 4]], margin: f64) -> Self {
        let finite = |f: &[Vec3; 4]| f.iter().flatten().all(|c| c.is_finite());
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut size = 0.0_f64;
        for f in faces.iter().filter(|f| finite(f)) {
            for k in 0..3 {
                let (l, h) = f
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| {
                        (l.min(c[k]), h.max(c[k]))
                    });
                size = size.max(h - l);
                lo[k] = lo[k].min(l - margin);
                hi[k] = hi[k].max(h + margin);
            }
        }
        if lo[0] > hi[0] {
            return Self::default();
        }
        let limit = (CELLS_PER_FACE * faces.len()).max(MIN_CELLS);
        let mut cell = size.max(margin).max(f64::MIN_POSITIVE);
        let dims = loop {
            let dims = [0, 1, 2].map(|k| ((hi[k] - lo[k]) / cell).floor() as usize + 1);
            let cells = dims.iter().try_fold(1_usize, |a, &n| a.checked_mul(n));
            if cells.is_some_and(|n| n <= limit) {
                break dims;
            }
            cell *= 2.0;
        };
        // Truncation is the floor on [0, ∞); below, both give cell 0.
        let index = |x: f64, k: usize| (((x - lo[k]) / cell).max(0.0) as usize).min(dims[k] - 1);
        let range = |f: &[Vec3; 4]| {
            let mut first = [usize::MAX; 3];
            let mut last = [0; 3];
            for c in f {
                for k in 0..3 {
                    first[k] = first[k].min(index(c[k] - margin, k));
                    last[k] = last[k].max(index(c[k] + margin, k));
                }
            }
            (first, last)
        };
        let cells_of = |(first, last): ([usize; 3], [usize; 3])| {
            (first[0]..=last[0]).flat_map(move |a| {
                (first[1]..=last[1]).flat_map(move |b| {
                    (first[2]..=last[2]).map(move |c| (a * dims[1] + b) * dims[2] + c)
                })
            })
        };
        let ranges: Vec<(usize, CellRange)> = faces
            .iter()
            .enumerate()
            .filter(|(_, f)| finite(f))
            .map(|(i, f)| (i, range(f)))
            .collect();
        let mut starts = vec![0_u32; dims[0] * dims[1] * dims[2] + 1];
        for &(_, r) in &ranges {
            for c in cells_of(r) {
                starts[c + 1] += 1;
            }
        }
        for c in 1..starts.len() {
            starts[c] += starts[c - 1];
        }
        let mut fill = starts.clone();
        let mut bucketed = vec![0_u32; starts.last().copied().unwrap_or(0) as usize];
        for &(i, r) in &ranges {
            for c in cells_of(r) {
                bucketed[fill[c] as usize] = i as u32;
                fill[c] += 1;
            }
        }
        Self {
            cell,
            origin: lo,
            beyond: [0, 1, 2].map(|k| lo[k] + (dims[k] + 1) as f64 * cell),
            dims,
            starts,
            faces: bucketed,
        }
    }

    /// Faces whose grown bounding box may contain `p`, ascending.
    pub fn near(&self, p: Vec3) -> &[u32] {
        // NaN fails the comparisons too.
        if !(0..3).all(|k| p[k] >= self.origin[k] && p[k] <= self.beyond[k]) {
            return &[];
        }
        let mut at = [0_usize; 3];
        for k in 0..3 {
            let i = (p[k] - self.origin[k]) / self.cell;
            // NaN fails both comparisons, so a non-finite point is near nothing. On
            // [0, dims) the cast truncates to the floor, with no call to `floor`.
            if !(i >= 0.0 && i < self.dims[k] as f64) {
                return &[];
            }
            at[k] = i as usize;
        }
        let c = (at[0] * self.dims[1] + at[1]) * self.dims[2] + at[2];
        &self.faces[self.starts[c] as usize..self.starts[c + 1] as usize]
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
        assert!(grid.near([f64::NAN, 1.0, 0.0]).is_empty());
        assert!(FaceGrid::new(&[], 0.1).near([0.0; 3]).is_empty());
    }

    /// A face's corners: a unit square at `at` tilted by `tilt` along z.
    fn face(at: Vec3, size: f64, tilt: f64) -> [Vec3; 4] {
        [
            at,
            [at[0] + size, at[1], at[2] + tilt],
            [at[0] + size, at[1] + size, at[2] + tilt],
            [at[0], at[1] + size, at[2]],
        ]
    }

    proptest::proptest! {
        /// The grid returns, ascending, every face whose bounding box grown by the
        /// margin holds the point, however far apart the faces lie (coarser cells).
        #[test]
        fn a_query_returns_every_face_within_the_margin(
            places in proptest::collection::vec(
                ([-1e3_f64..1e3, -1e3_f64..1e3, -1e3_f64..1e3], 0.01_f64..2.0, -1.0_f64..1.0),
                1..60,
            ),
            margin in 0.001_f64..0.5,
            probes in proptest::collection::vec((0_usize..60, [-1.0_f64..3.0, -1.0_f64..3.0, -1.5_f64..1.5]), 1..40),
        ) {
            let faces: Vec<[Vec3; 4]> = places.iter().map(|&(at, s, t)| face(at, s, t)).collect();
            let grid = FaceGrid::new(&faces, margin);
            for (i, offset) in probes {
                let f = &faces[i % faces.len()];
                let p = [0, 1, 2].map(|k| f[0][k] + offset[k]);
                let near = grid.near(p);
                proptest::prop_assert!(near.windows(2).all(|w| w[0] < w[1]));
                for (j, g) in faces.iter().enumerate() {
                    let inside = (0..3).all(|k| {
                        let lo = g.iter().map(|c| c[k]).fold(f64::INFINITY, f64::min) - margin;
                        let hi = g.iter().map(|c| c[k]).fold(f64::NEG_INFINITY, f64::max) + margin;
                        (lo..=hi).contains(&p[k])
                    });
                    if inside {
                        proptest::prop_assert!(near.contains(&(j as u32)), "face {j} missing at {p:?}");
                    }
                }
            }
        }
    }
}
