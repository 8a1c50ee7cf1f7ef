//! Structured mesh generators: boxes (plates, bars) with grading and a rectangular
//! opening, and O-grid cylinders (full or quarter).
use std::collections::BTreeMap;
use std::f64::consts::FRAC_PI_4;

use hvi_case::Axis;
use hvi_case::fem::{Opening, Sector};

use super::Mesh;

/// A generator input that cannot give a mesh; `key` is relative to the `mesh` table.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("key `{key}`: {message}")]
pub struct GenerateError {
    /// Key of the offending input, relative to the `mesh` table (`elements_axial`).
    pub key: &'static str,
    /// What is wrong with it.
    pub message: String,
}

fn err(key: &'static str, message: String) -> GenerateError {
    GenerateError { key, message }
}

/// Node coordinates along one axis: `n` elements from `lo` to `hi` whose sizes grow
/// geometrically so that last/first = `ratio`.
fn graded(lo: f64, hi: f64, n: usize, ratio: f64) -> Vec<f64> {
    let mut t = Vec::with_capacity(n + 1);
    if n == 1 || (ratio - 1.0).abs() < 1e-12 {
        t.extend((0..=n).map(|i| i as f64 / n as f64));
    } else {
        let q = ratio.powf(1.0 / (n as f64 - 1.0));
        let total: f64 = (0..n).map(|k| q.powi(k as i32)).sum();
        let mut s = 0.0;
        t.push(0.0);
        for k in 0..n {
            s += q.powi(k as i32);
            t.push(s / total);
        }
    }
    let mut x: Vec<f64> = t.iter().map(|&ti| lo + (hi - lo) * ti).collect();
    x[n] = hi;
    x
}

/// Structured box `min`–`max` with `elements` per axis, `grading` (last/first element
/// size per axis) and an optional rectangular through-opening. Nodes and elements are
/// numbered x fastest, then y, then z. Face sets `xmin` … `zmax` and, with an opening,
/// `opening`.
pub fn block(
    min: [f64; 3],
    max: [f64; 3],
    elements: [usize; 3],
    grading: [f64; 3],
    opening: Option<&Opening>,
) -> Result<Mesh, GenerateError> {
    for i in 0..3 {
        if !min[i].is_finite() || !max[i].is_finite() || max[i] <= min[i] {
            return Err(err(
                "max",
                format!("must exceed `min` in every axis, got min {min:?}, max {max:?}"),
            ));
        }
        if elements[i] == 0 {
            return Err(err(
                "elements",
                format!("must be ≥ 1 in every axis, got {elements:?}"),
            ));
        }
        if !grading[i].is_finite() || grading[i] <= 0.0 {
            return Err(err("grading", format!("must be > 0, got {grading:?}")));
        }
    }
    let [nx, ny, nz] = elements;
    let coords = [0, 1, 2].map(|i| graded(min[i], max[i], elements[i], grading[i]));
    let node = |i: usize, j: usize, k: usize| (i + (nx + 1) * (j + (ny + 1) * k)) as u32;

    // Opening: element index ranges in the two in-plane axes.
    let hole = match opening {
        None => None,
        Some(o) => {
            let a = o.axis.index();
            let plane: Vec<usize> = (0..3).filter(|&i| i != a).collect();
            let mut ranges = [(0usize, 0usize); 2];
            for (r, (&ax, (&lo, &hi))) in plane.iter().zip(o.min.iter().zip(&o.max)).enumerate() {
                let tol = 1e-9 * (max[ax] - min[ax]);
                let find = |v: f64, key: &'static str| {
                    coords[ax]
                        .iter()
                        .position(|&c| (c - v).abs() <= tol)
                        .ok_or_else(|| {
                            err(
                                key,
                                format!(
                                    "opening bound {v} is not on a grid line of axis {ax} ({:?} …)",
                                    &coords[ax][..coords[ax].len().min(4)]
                                ),
                            )
                        })
                };
                let (i0, i1) = (find(lo, "opening.min")?, find(hi, "opening.max")?);
                if i1 <= i0 {
                    return Err(err(
                        "opening.max",
                        format!("must exceed opening.min, got {lo} … {hi}"),
                    ));
                }
                ranges[r] = (i0, i1);
            }
            Some((a, plane, ranges))
        }
    };
    let in_hole = |ijk: [usize; 3]| {
        hole.as_ref().is_some_and(|(_, plane, ranges)| {
            plane
                .iter()
                .zip(ranges)
                .all(|(&ax, &(i0, i1))| ijk[ax] >= i0 && ijk[ax] < i1)
        })
    };

    let mut mesh = Mesh::default();
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                mesh.positions
                    .push([coords[0][i], coords[1][j], coords[2][k]]);
            }
        }
    }
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if in_hole([i, j, k]) {
                    continue;
                }
                mesh.elements.push([
                    node(i, j, k),
                    node(i + 1, j, k),
                    node(i + 1, j + 1, k),
                    node(i, j + 1, k),
                    node(i, j, k + 1),
                    node(i + 1, j, k + 1),
                    node(i + 1, j + 1, k + 1),
                    node(i, j + 1, k + 1),
                ]);
            }
        }
    }
    if mesh.elements.is_empty() {
        return Err(err("opening", "removes every element".into()));
    }
    mesh.node_ids = (1..=mesh.positions.len() as u64).collect();
    mesh.element_ids = (1..=mesh.elements.len() as u64).collect();
    mesh.element_part = vec![0; mesh.elements.len()];
    mesh.drop_unused_nodes();

    let tol = 1e-9 * (0..3).map(|i| max[i] - min[i]).fold(0.0, f64::max);
    let names = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"];
    let mut sets: BTreeMap<&str, Vec<[u32; 4]>> = BTreeMap::new();
    for face in mesh.boundary_faces() {
        let p = face.map(|n| mesh.positions[n as usize]);
        let on = |axis: usize, v: f64| p.iter().all(|q| (q[axis] - v).abs() <= tol);
        let mut name = "opening";
        for axis in 0..3 {
            if on(axis, min[axis]) {
                name = names[2 * axis];
            } else if on(axis, max[axis]) {
                name = names[2 * axis + 1];
            }
        }
        sets.entry(name).or_default().push(face);
    }
    for (name, faces) in sets {
        mesh.add_face_set(name.to_owned(), faces);
    }
    Ok(mesh)
}

/// (u, v, w) unit axes of a cylinder along `axis`, right-handed: z → (x, y, z),
/// x → (y, z, x), y → (z, x, y).
fn frame(axis: Axis) -> [usize; 3] {
    match axis {
        Axis::X => [1, 2, 0],
        Axis::Y => [2, 0, 1],
        Axis::Z => [0, 1, 2],
    }
}

/// O-grid cylinder: per quarter an inner square of side 0.55 R (`ns` × `ns` elements)
/// and two ring blocks (`ns` × `nr`) out to the mantle; `nw` layers along the axis.
/// Face sets `base`, `top`, `mantle` and, for a quarter, the symmetry faces named after
/// the global axis they are normal to (`xmin`, `ymin`, …).
#[allow(clippy::too_many_arguments)]
pub fn cylinder(
    base: [f64; 3],
    axis: Axis,
    radius: f64,
    length: f64,
    ns: usize,
    nr: usize,
    nw: usize,
    sector: Sector,
) -> Result<Mesh, GenerateError> {
    if !radius.is_finite() || radius <= 0.0 {
        return Err(err("radius", format!("must be > 0, got {radius}")));
    }
    if !length.is_finite() || length <= 0.0 {
        return Err(err("length", format!("must be > 0, got {length}")));
    }
    for (key, n) in [
        ("elements_square", ns),
        ("elements_radial", nr),
        ("elements_axial", nw),
    ] {
        if n == 0 {
            return Err(err(key, "must be ≥ 1".into()));
        }
    }
    // 2D quarter: points and counter-clockwise quads in (u, v).
    let s = 0.55 * radius;
    let mut pts: Vec<[f64; 2]> = Vec::new();
    let mut quads: Vec<[usize; 4]> = Vec::new();
    let mut grid = |rows: usize, cols: usize, f: &dyn Fn(usize, usize) -> [f64; 2], swap: bool| {
        let start = pts.len();
        for j in 0..=rows {
            for i in 0..=cols {
                pts.push(f(i, j));
            }
        }
        let id = |i: usize, j: usize| start + i + (cols + 1) * j;
        for j in 0..rows {
            for i in 0..cols {
                let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
                quads.push(if swap { [q[0], q[3], q[2], q[1]] } else { q });
            }
        }
    };
    let n = ns as f64;
    let m = nr as f64;
    grid(ns, ns, &|i, j| [s * i as f64 / n, s * j as f64 / n], false);
    // Ring block between the square edge u = s and the arc 0…45°; i radial, j tangential.
    let ring = |i: usize, j: usize| {
        let t = i as f64 / m;
        let th = FRAC_PI_4 * j as f64 / n;
        let e = [s, s * j as f64 / n];
        let a = [radius * th.cos(), radius * th.sin()];
        [(1.0 - t) * e[0] + t * a[0], (1.0 - t) * e[1] + t * a[1]]
    };
    grid(ns, nr, &ring, false);
    // Its mirror across the diagonal (u ↔ v) flips orientation.
    grid(
        ns,
        nr,
        &|i, j| {
            let p = ring(i, j);
            [p[1], p[0]]
        },
        true,
    );

    let rotations = match sector {
        Sector::Quarter => 1,
        Sector::Full => 4,
    };
    let [iu, iv, iw] = frame(axis);
    let mut mesh = Mesh::default();
    for r in 0..rotations {
        let (c, sn) = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][r];
        let mut layer = Mesh::default();
        for k in 0..=nw {
            let w = length * k as f64 / nw as f64;
            for p in &pts {
                let (u, v) = (c * p[0] - sn * p[1], sn * p[0] + c * p[1]);
                let mut x = base;
                x[iu] += u;
                x[iv] += v;
                x[iw] += w;
                layer.positions.push(x);
            }
        }
        let np = pts.len() as u32;
        for k in 0..nw as u32 {
            for q in &quads {
                let b = q.map(|i| i as u32 + k * np);
                layer.elements.push([
                    b[0],
                    b[1],
                    b[2],
                    b[3],
                    b[0] + np,
                    b[1] + np,
                    b[2] + np,
                    b[3] + np,
                ]);
            }
        }
        layer.node_ids = (1..=layer.positions.len() as u64).collect();
        layer.element_ids = (1..=layer.elements.len() as u64).collect();
        layer.element_part = vec![0; layer.elements.len()];
        mesh.append(layer, 0, "", false, 0.0);
    }
    // Join the block seams (and, for a full cylinder, the quarters).
    mesh.merge_coincident_nodes(1e-9 * radius);

    let tol = 1e-9 * radius.max(length);
    let axis_names = ["x", "y", "z"];
    let mut sets: BTreeMap<String, Vec<[u32; 4]>> = BTreeMap::new();
    for face in mesh.boundary_faces() {
        let p = face.map(|n| mesh.positions[n as usize]);
        let all = |f: &dyn Fn(&[f64; 3]) -> bool| p.iter().all(f);
        let name = if all(&|q| (q[iw] - base[iw]).abs() <= tol) {
            "base".to_owned()
        } else if all(&|q| (q[iw] - base[iw] - length).abs() <= tol) {
            "top".to_owned()
        } else if all(&|q| (q[iu] - base[iu]).abs() <= tol) {
            format!("{}min", axis_names[iu])
        } else if all(&|q| (q[iv] - base[iv]).abs() <= tol) {
            format!("{}min", axis_names[iv])
        } else {
            "mantle".to_owned()
        };
        sets.entry(name).or_default().push(face);
    }
    for (name, faces) in sets {
        mesh.add_face_set(name, faces);
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn volume(mesh: &Mesh) -> f64 {
        mesh.elements
            .iter()
            .map(|c| {
                crate::hex8::Gradient::new(&crate::hex8::by_component(
                    &c.map(|n| mesh.positions[n as usize]),
                ))
                .volume
            })
            .sum()
    }

    #[test]
    fn graded_box_spans_its_bounds() {
        let x = graded(0.0, 1.0, 4, 8.0);
        assert_eq!(x[0], 0.0);
        assert_eq!(x[4], 1.0);
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        assert!((h[3] / h[0] - 8.0).abs() < 1e-12);
        let m = block([0.0; 3], [1.0, 2.0, 3.0], [3, 4, 5], [2.0, 1.0, 0.5], None).unwrap();
        assert_eq!(m.elements.len(), 60);
        assert_eq!(m.positions.len(), 4 * 5 * 6);
        assert!((volume(&m) - 6.0).abs() < 1e-12);
        assert!(m.find_bad_element().is_none());
        assert_eq!(m.segment_sets["zmax"].len(), 12);
        assert_eq!(m.node_sets["xmin"].len(), 30);
    }

    #[test]
    fn opening_removes_a_rectangle_and_names_its_rim() {
        let o = Opening {
            axis: Axis::Z,
            min: [0.0, 0.0],
            max: [0.5, 0.5],
        };
        let m = block([0.0; 3], [1.0, 1.0, 0.1], [4, 4, 1], [1.0; 3], Some(&o)).unwrap();
        assert_eq!(m.elements.len(), 12);
        assert!((volume(&m) - 0.075).abs() < 1e-14);
        assert_eq!(m.segment_sets["opening"].len(), 4);
        let bad = Opening {
            axis: Axis::Z,
            min: [0.0, 0.0],
            max: [0.3, 0.5],
        };
        let e = block([0.0; 3], [1.0, 1.0, 0.1], [4, 4, 1], [1.0; 3], Some(&bad)).unwrap_err();
        assert_eq!(e.key, "opening.max");
    }

    #[test]
    fn cylinder_volume_converges_to_pi_r2_l() {
        for sector in [Sector::Full, Sector::Quarter] {
            let m = cylinder([0.0; 3], Axis::Z, 1.0, 2.0, 6, 6, 3, sector).unwrap();
            assert!(m.find_bad_element().is_none());
            let exact =
                std::f64::consts::PI * 2.0 / if sector == Sector::Quarter { 4.0 } else { 1.0 };
            let v = volume(&m);
            // Chord approximation of the arc: 48 segments per circle, relative error < 0.3 %.
            assert!(v < exact && v > 0.997 * exact, "{v} vs {exact}");
            let per_quarter = 6 * 6 + 2 * 6 * 6;
            assert_eq!(
                m.elements.len(),
                per_quarter * 3 * if sector == Sector::Quarter { 1 } else { 4 }
            );
            // Every node on the mantle set lies on the radius.
            for &n in &m.node_sets["mantle"] {
                let p = m.positions[n as usize];
                assert!(((p[0] * p[0] + p[1] * p[1]).sqrt() - 1.0).abs() < 1e-12);
            }
            if sector == Sector::Quarter {
                assert!(m.node_sets.contains_key("xmin") && m.node_sets.contains_key("ymin"));
            } else {
                assert!(!m.node_sets.contains_key("xmin"));
                // One watertight body: the boundary is base, top and mantle only.
                assert_eq!(m.boundary_faces().len(), 2 * 4 * per_quarter + 8 * 6 * 3);
            }
        }
    }
}
