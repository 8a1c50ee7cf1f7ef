//! Particle counts of the SPH parts without building them, and the overlap of two
//! parts' shapes: what `load` refuses (a part with no particles, overlapping parts) and
//! what the size estimates start from ([`crate::sizes`]).
//!
//! The counts follow the lattice rule of the SPH solver's `fill_shape` point for point
//! (the SPH solver's tests compare the two): points at cell centres, boxes filled with a
//! whole number of cells per axis, spheres and cylinders from a lattice anchored at their
//! centre, every point kept only on the material side of every symmetry plane. A box is
//! counted exactly in O(1), a cylinder in O(axial cells + radial cells), a sphere in
//! O(radial cells²) up to [`EXACT_SPHERE_CELLS`] cells across; beyond that (spacings far
//! below anything that could run) the count is estimated from the volume.
use std::f64::consts::PI;

use crate::{Axis, Shape, Side, SymmetryPlane};

/// Most lattice cells across a sphere's radius that [`count`] counts exactly (the
/// count then takes up to 4 · 2048² ≈ 1.7e7 cheap steps, a few milliseconds).
pub const EXACT_SPHERE_CELLS: i64 = 2048;

/// Most cells along one axis counted one by one (a cylinder's length or a sphere's or
/// cylinder's width); above it the per-axis count is computed from the lengths.
const EXACT_AXIS_CELLS: i64 = 1 << 22;

/// Particles of one part: the count and whether it is exact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatticeCount {
    /// Number of lattice points (particles); a float so that absurd spacings count too.
    pub points: f64,
    /// `points` is the exact count `fill_shape` will produce (else a volume estimate,
    /// within a few per cent for the shapes it is used on).
    pub exact: bool,
}

/// Number of particles that `shape` at spacing `dx` (m) gives on the material side of
/// `planes`, without generating them.
pub fn count(shape: &Shape, dx: f64, planes: &[SymmetryPlane]) -> LatticeCount {
    match shape {
        Shape::Box { min, max } => count_box(min, max, dx, planes),
        Shape::Sphere { center, radius } => count_sphere(center, *radius, dx, planes),
        Shape::Cylinder {
            base,
            axis,
            radius,
            length,
        } => count_cylinder(base, *axis, *radius, *length, dx, planes),
    }
}

fn count_box(min: &[f64; 3], max: &[f64; 3], dx: f64, planes: &[SymmetryPlane]) -> LatticeCount {
    let mut lo = *min;
    let mut hi = *max;
    for s in planes {
        let k = s.axis.index();
        match s.keep {
            Side::Above => lo[k] = lo[k].max(s.position),
            Side::Below => hi[k] = hi[k].min(s.position),
        }
    }
    let mut points = 1.0;
    for k in 0..3 {
        let len = (hi[k] - lo[k]).max(0.0);
        points *= if len > 0.0 {
            (len / dx).round().max(1.0)
        } else {
            0.0
        };
    }
    LatticeCount {
        points,
        exact: true,
    }
}

/// Whether coordinate `x` on axis `axis` is on the material side of every plane normal
/// to that axis (the per-axis part of the solver's material-side test).
fn kept(x: f64, axis: usize, planes: &[SymmetryPlane]) -> bool {
    planes
        .iter()
        .filter(|s| s.axis.index() == axis)
        .all(|s| match s.keep {
            Side::Above => x >= s.position,
            Side::Below => x <= s.position,
        })
}

/// The indices `i` in `lo..hi` whose coordinate `coord(i)` is kept on `axis`, as a
/// half-open range (the kept set of a monotonic coordinate is an interval); `None`
/// when the range is too long to scan.
fn kept_range(
    lo: i64,
    hi: i64,
    axis: usize,
    planes: &[SymmetryPlane],
    coord: impl Fn(i64) -> f64,
) -> Option<(i64, i64)> {
    if hi - lo > EXACT_AXIS_CELLS {
        return None;
    }
    let mut first = None;
    let mut last = lo;
    for i in lo..hi {
        if kept(coord(i), axis, planes) {
            first.get_or_insert(i);
            last = i + 1;
        }
    }
    Some(first.map_or((0, 0), |f| (f, last)))
}

/// Length of `[centre − half, centre + half]` on `axis` that the planes keep (m).
fn kept_length(centre: f64, half: f64, axis: usize, planes: &[SymmetryPlane]) -> f64 {
    let (mut lo, mut hi) = (centre - half, centre + half);
    for s in planes.iter().filter(|s| s.axis.index() == axis) {
        match s.keep {
            Side::Above => lo = lo.max(s.position),
            Side::Below => hi = hi.min(s.position),
        }
    }
    (hi - lo).max(0.0)
}

/// Number of the indices `k` in `lo..hi` with |k + ½| ≤ `reach` + ½, where the
/// symmetric set is `-1 - reach ..= reach` (`reach` < 0: none).
fn symmetric_overlap(reach: i64, lo: i64, hi: i64) -> i64 {
    if reach < 0 {
        return 0;
    }
    let (a, b) = ((-1 - reach).max(lo), (reach + 1).min(hi));
    (b - a).max(0)
}

/// Largest `k` in `0..m` with `inside(k)` (monotonic: true up to some k), or −1.
fn reach(m: i64, estimate: f64, inside: impl Fn(i64) -> bool) -> i64 {
    let mut k = if estimate.is_finite() {
        (estimate.floor() as i64).clamp(-1, m - 1)
    } else {
        -1
    };
    while k + 1 < m && inside(k + 1) {
        k += 1;
    }
    while k >= 0 && !inside(k) {
        k -= 1;
    }
    k
}

fn count_sphere(center: &[f64; 3], radius: f64, dx: f64, planes: &[SymmetryPlane]) -> LatticeCount {
    let cells = (radius / dx).ceil();
    let estimate = || {
        let kept: f64 = (0..3)
            .map(|k| kept_length(center[k], radius, k, planes) / (2.0 * radius))
            .product();
        LatticeCount {
            points: 4.0 / 3.0 * PI * (radius / dx).powi(3) * kept,
            exact: false,
        }
    };
    if !(cells.is_finite() && cells < EXACT_SPHERE_CELLS as f64) {
        return estimate();
    }
    let m = cells as i64 + 1;
    let off = |i: i64| (i as f64 + 0.5) * dx;
    let ranges: Vec<(i64, i64)> = match (0..3)
        .map(|k| kept_range(-m, m, k, planes, |i| center[k] + off(i)))
        .collect::<Option<Vec<_>>>()
    {
        Some(r) => r,
        None => return estimate(),
    };
    let r2 = radius * radius;
    let mut points = 0_i64;
    for i in ranges[0].0..ranges[0].1 {
        let a = off(i);
        for j in ranges[1].0..ranges[1].1 {
            let b = off(j);
            let rest = r2 - a * a - b * b;
            if rest < 0.0 {
                continue;
            }
            let inside = |k: i64| {
                let c = off(k);
                a * a + b * b + c * c <= r2
            };
            let k = reach(m, rest.sqrt() / dx - 0.5, inside);
            points += symmetric_overlap(k, ranges[2].0, ranges[2].1);
        }
    }
    LatticeCount {
        points: points as f64,
        exact: true,
    }
}

fn count_cylinder(
    base: &[f64; 3],
    axis: Axis,
    radius: f64,
    length: f64,
    dx: f64,
    planes: &[SymmetryPlane],
) -> LatticeCount {
    let a = axis.index();
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    let n_axial = (length / dx).round().max(1.0);
    let cells = (radius / dx).ceil();
    let estimate = || {
        let mut centre = *base;
        centre[a] += 0.5 * length;
        let kept = kept_length(centre[a], 0.5 * length, a, planes) / length
            * kept_length(centre[b], radius, b, planes)
            / (2.0 * radius)
            * kept_length(centre[c], radius, c, planes)
            / (2.0 * radius);
        LatticeCount {
            points: PI * (radius / dx).powi(2) * n_axial * kept,
            exact: false,
        }
    };
    if !(n_axial < EXACT_AXIS_CELLS as f64 && cells < EXACT_AXIS_CELLS as f64) {
        return estimate();
    }
    let n_axial = n_axial as i64;
    let d_axial = length / n_axial as f64;
    let m = cells as i64 + 1;
    let off = |i: i64| (i as f64 + 0.5) * dx;
    let axial = kept_range(0, n_axial, a, planes, |s| {
        base[a] + (s as f64 + 0.5) * d_axial
    });
    let across_b = kept_range(-m, m, b, planes, |i| base[b] + off(i));
    let across_c = kept_range(-m, m, c, planes, |j| base[c] + off(j));
    let (Some(axial), Some(across_b), Some(across_c)) = (axial, across_b, across_c) else {
        return estimate();
    };
    let r2 = radius * radius;
    let mut disc = 0_i64;
    for i in across_b.0..across_b.1 {
        let u = off(i);
        let rest = r2 - u * u;
        if rest < 0.0 {
            continue;
        }
        let inside = |j: i64| {
            let w = off(j);
            u * u + w * w <= r2
        };
        let j = reach(m, rest.sqrt() / dx - 0.5, inside);
        disc += symmetric_overlap(j, across_c.0, across_c.1);
    }
    LatticeCount {
        points: ((axial.1 - axial.0) * disc) as f64,
        exact: true,
    }
}

/// Axis-aligned bounds of a shape (m): lowest and highest corner.
pub fn bounds(shape: &Shape) -> ([f64; 3], [f64; 3]) {
    match shape {
        Shape::Box { min, max } => (*min, *max),
        Shape::Sphere { center, radius } => (
            std::array::from_fn(|k| center[k] - radius),
            std::array::from_fn(|k| center[k] + radius),
        ),
        Shape::Cylinder {
            base,
            axis,
            radius,
            length,
        } => {
            let a = axis.index();
            let lo = std::array::from_fn(|k| if k == a { base[k] } else { base[k] - radius });
            let hi = std::array::from_fn(|k| {
                if k == a {
                    base[k] + length
                } else {
                    base[k] + radius
                }
            });
            (lo, hi)
        }
    }
}

/// Bounds of a shape clipped to the material side of the symmetry planes (m).
fn kept_bounds(shape: &Shape, planes: &[SymmetryPlane]) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = bounds(shape);
    for s in planes {
        let k = s.axis.index();
        match s.keep {
            Side::Above => lo[k] = lo[k].max(s.position),
            Side::Below => hi[k] = hi[k].min(s.position),
        }
    }
    (lo, hi)
}

/// How deep two shapes interpenetrate (m): > 0 when they share volume on the material
/// side of the symmetry planes, ≤ 0 when they are apart or only touch.
///
/// Exact for box–box (the smallest overlap of the clipped bounds over the three axes),
/// sphere–sphere (r₁ + r₂ − |c₁ − c₂|) and sphere–box (r − distance from the centre to
/// the box); a cylinder counts as its bounding box, so a sphere or box near the rim
/// of a cylinder's end, outside the cylinder but inside its bounds, counts as
/// overlapping (no shipped case places one there).
pub fn overlap_depth(a: &Shape, b: &Shape, planes: &[SymmetryPlane]) -> f64 {
    let (alo, ahi) = kept_bounds(a, planes);
    let (blo, bhi) = kept_bounds(b, planes);
    let boxes = (0..3)
        .map(|k| ahi[k].min(bhi[k]) - alo[k].max(blo[k]))
        .fold(f64::INFINITY, f64::min);
    if boxes <= 0.0 {
        return boxes;
    }
    let sphere_box = |center: &[f64; 3], radius: f64, lo: &[f64; 3], hi: &[f64; 3]| {
        let d2: f64 = (0..3)
            .map(|k| {
                let gap = (lo[k] - center[k]).max(center[k] - hi[k]).max(0.0);
                gap * gap
            })
            .sum();
        (radius - d2.sqrt()).min(boxes)
    };
    match (a, b) {
        (
            Shape::Sphere {
                center: c1,
                radius: r1,
            },
            Shape::Sphere {
                center: c2,
                radius: r2,
            },
        ) => {
            let d2: f64 = (0..3).map(|k| (c1[k] - c2[k]).powi(2)).sum();
            (r1 + r2 - d2.sqrt()).min(boxes)
        }
        (Shape::Sphere { center, radius }, _) => sphere_box(center, *radius, &blo, &bhi),
        (_, Shape::Sphere { center, radius }) => sphere_box(center, *radius, &alo, &ahi),
        _ => boxes,
    }
}

/// Whether any point of `shape` (clipped by the planes) lies inside the box
/// `min`..`max` (m), by bounds.
pub fn meets_box(shape: &Shape, planes: &[SymmetryPlane], min: &[f64; 3], max: &[f64; 3]) -> bool {
    let (lo, hi) = kept_bounds(shape, planes);
    (0..3).all(|k| lo[k] <= max[k] && hi[k] >= min[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(axis: Axis, position: f64, keep: Side) -> SymmetryPlane {
        SymmetryPlane {
            axis,
            position,
            keep,
        }
    }

    #[test]
    fn a_box_counts_its_cells() {
        let shape = Shape::Box {
            min: [0.0; 3],
            max: [1.0, 2.0, 3.0],
        };
        assert_eq!(count(&shape, 0.5, &[]).points, 2.0 * 4.0 * 6.0);
        let behind = [plane(Axis::X, 2.0, Side::Above)];
        assert_eq!(count(&shape, 0.5, &behind).points, 0.0);
    }

    #[test]
    fn a_sphere_smaller_than_half_a_diagonal_has_no_points() {
        let tiny = Shape::Sphere {
            center: [0.0; 3],
            radius: 1e-9,
        };
        assert_eq!(count(&tiny, 1e-4, &[]).points, 0.0);
        let just = Shape::Sphere {
            center: [0.0; 3],
            radius: 0.8661 * 1e-4,
        };
        assert_eq!(count(&just, 1e-4, &[]).points, 8.0);
    }

    #[test]
    fn a_huge_sphere_is_estimated_from_its_volume() {
        let shape = Shape::Sphere {
            center: [0.0; 3],
            radius: 1e-2,
        };
        let c = count(&shape, 1e-7, &[]);
        assert!(!c.exact);
        let volume = 4.0 / 3.0 * PI * 1e-6 / 1e-21;
        assert!((c.points / volume - 1.0).abs() < 1e-12);
        let exact = count(&shape, 1e-2 / 100.0, &[]);
        assert!(exact.exact);
        assert!((exact.points / (4.0 / 3.0 * PI * 1e6) - 1.0).abs() < 0.01);
    }

    #[test]
    fn overlap_of_shapes() {
        let a = Shape::Box {
            min: [0.0; 3],
            max: [1.0; 3],
        };
        let b = Shape::Box {
            min: [1.0, 0.0, 0.0],
            max: [2.0, 1.0, 1.0],
        };
        assert!(overlap_depth(&a, &b, &[]) <= 0.0);
        assert!(overlap_depth(&a, &a, &[]) > 0.9);
        let corner = Shape::Sphere {
            center: [1.5, 1.5, 1.5],
            radius: 0.8,
        };
        assert!(overlap_depth(&a, &corner, &[]) < 0.0);
        let mirrored = Shape::Box {
            min: [-1.0, 0.0, 0.0],
            max: [-0.5, 1.0, 1.0],
        };
        let wide = Shape::Box {
            min: [-1.0, 0.0, 0.0],
            max: [1.0, 1.0, 1.0],
        };
        let x0 = [plane(Axis::X, 0.0, Side::Above)];
        assert!(overlap_depth(&mirrored, &wide, &x0) <= 0.0);
    }
}
