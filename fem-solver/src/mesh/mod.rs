//! The FE mesh: nodes, 8-node hexahedra, parts, node sets and face-segment sets, with
//! the structured generators and the file readers.
use std::collections::{BTreeMap, HashMap};

use crate::hex8;

pub mod generate;
pub mod gmsh;
pub mod keyword;

/// Translations fixed at a node, as a bit mask: 1 = x, 2 = y, 4 = z.
pub type DofMask = u8;

/// A mesh (structure of arrays). Node and element indices are 0-based `u32`; the
/// `*_ids` arrays carry the user's 1-based ids (from a file, or index + 1).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Node coordinates (m).
    pub positions: Vec<[f64; 3]>,
    /// User id of each node (1-based; from the file, or index + 1).
    pub node_ids: Vec<u64>,
    /// Connectivity in the order of [`hex8::NATURAL`].
    pub elements: Vec<[u32; 8]>,
    /// User id of each element (1-based; from the file, or index + 1).
    pub element_ids: Vec<u64>,
    /// Part index of each element (into the caller's part list).
    pub element_part: Vec<u32>,
    /// Named node sets (sorted, unique node indices).
    pub node_sets: BTreeMap<String, Vec<u32>>,
    /// Named face-segment sets: quads with outward normal by the right-hand rule.
    pub segment_sets: BTreeMap<String, Vec<[u32; 4]>>,
    /// Single-point constraints read from a file: (node, fixed translations).
    pub spc: Vec<(u32, DofMask)>,
}

/// An element whose corner Jacobian is not positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BadElement {
    /// Element index.
    pub index: usize,
    /// [`hex8::corner_quality`] (≤ 0).
    pub quality: f64,
}

impl Mesh {
    /// The first element that is inverted or degenerate (non-positive Jacobian at a
    /// corner), if any.
    pub fn find_bad_element(&self) -> Option<BadElement> {
        self.elements.iter().enumerate().find_map(|(index, conn)| {
            let x = conn.map(|n| self.positions[n as usize]);
            let quality = hex8::corner_quality(&x);
            (quality.is_nan() || quality <= 0.0).then_some(BadElement { index, quality })
        })
    }

    /// Boundary faces: element faces that no other element shares, each with its outward
    /// orientation, in element order then [`hex8::FACES`] order.
    pub fn boundary_faces(&self) -> Vec<[u32; 4]> {
        let mut count: HashMap<[u32; 4], u32> = HashMap::with_capacity(self.elements.len() * 3);
        let key = |f: [u32; 4]| {
            let mut k = f;
            k.sort_unstable();
            k
        };
        for conn in &self.elements {
            for f in hex8::FACES {
                *count.entry(key(f.map(|i| conn[i]))).or_insert(0) += 1;
            }
        }
        let mut out = Vec::new();
        for conn in &self.elements {
            for f in hex8::FACES {
                let face = f.map(|i| conn[i]);
                if count[&key(face)] == 1 {
                    out.push(face);
                }
            }
        }
        out
    }

    /// Adds a named segment set and the node set of its nodes under the same name.
    pub fn add_face_set(&mut self, name: String, faces: Vec<[u32; 4]>) {
        let mut nodes: Vec<u32> = faces.iter().flatten().copied().collect();
        nodes.sort_unstable();
        nodes.dedup();
        self.node_sets.insert(name.clone(), nodes);
        self.segment_sets.insert(name, faces);
    }

    /// Appends `other`, its elements in part `part`, its set names prefixed with
    /// `prefix` + `.` (a set already called `prefix.*` keeps its name). With `merge`,
    /// nodes of `other` that coincide with existing nodes (within `tolerance`, m) are
    /// merged into them, which joins conformal parts into one body.
    pub fn append(&mut self, other: Mesh, part: u32, prefix: &str, merge: bool, tolerance: f64) {
        let base = self.positions.len() as u32;
        let mut map: Vec<u32> = Vec::with_capacity(other.positions.len());
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        if merge && !self.positions.is_empty() {
            for (i, p) in self.positions.iter().enumerate() {
                grid.entry(cell(p, tolerance)).or_default().push(i as u32);
            }
        }
        let mut next = base;
        for (p, id) in other.positions.iter().zip(&other.node_ids) {
            let found = if merge {
                find_near(&grid, &self.positions, p, tolerance)
            } else {
                None
            };
            match found {
                Some(i) => map.push(i),
                None => {
                    map.push(next);
                    next += 1;
                    self.positions.push(*p);
                    self.node_ids.push(*id);
                }
            }
        }
        // Renumber appended node ids that collide with existing ones: keep file ids when
        // the mesh is the first, else use index + 1.
        if base > 0 {
            for (k, id) in self.node_ids.iter_mut().enumerate().skip(base as usize) {
                *id = k as u64 + 1;
            }
        }
        let ebase = self.elements.len();
        for (conn, id) in other.elements.iter().zip(&other.element_ids) {
            self.elements.push(conn.map(|n| map[n as usize]));
            self.element_ids.push(if ebase == 0 {
                *id
            } else {
                (self.element_ids.len() + 1) as u64
            });
            self.element_part.push(part);
        }
        let rename = |name: String| {
            if name.starts_with(&format!("{prefix}.")) {
                name
            } else {
                format!("{prefix}.{name}")
            }
        };
        for (name, nodes) in other.node_sets {
            let mut v: Vec<u32> = nodes.iter().map(|&n| map[n as usize]).collect();
            v.sort_unstable();
            v.dedup();
            self.node_sets.insert(rename(name), v);
        }
        for (name, segs) in other.segment_sets {
            let v = segs.iter().map(|s| s.map(|n| map[n as usize])).collect();
            self.segment_sets.insert(rename(name), v);
        }
        self.spc
            .extend(other.spc.iter().map(|&(n, m)| (map[n as usize], m)));
    }

    /// Merges nodes that coincide within `tolerance` (m) into the first of them, keeping
    /// the order of the survivors; sets and constraints follow.
    pub fn merge_coincident_nodes(&mut self, tolerance: f64) {
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let mut kept: Vec<[f64; 3]> = Vec::with_capacity(self.positions.len());
        let mut ids = Vec::with_capacity(self.positions.len());
        let mut map = Vec::with_capacity(self.positions.len());
        for (p, id) in self.positions.iter().zip(&self.node_ids) {
            match find_near(&grid, &kept, p, tolerance) {
                Some(i) => map.push(i),
                None => {
                    let i = kept.len() as u32;
                    grid.entry(cell(p, tolerance)).or_default().push(i);
                    kept.push(*p);
                    ids.push(*id);
                    map.push(i);
                }
            }
        }
        self.positions = kept;
        self.node_ids = ids;
        self.remap_nodes(&map);
    }

    /// Applies `map` (old node index → new) to connectivity, sets and constraints.
    fn remap_nodes(&mut self, map: &[u32]) {
        for conn in &mut self.elements {
            *conn = conn.map(|n| map[n as usize]);
        }
        for nodes in self.node_sets.values_mut() {
            for n in nodes.iter_mut() {
                *n = map[*n as usize];
            }
            nodes.sort_unstable();
            nodes.dedup();
        }
        for segs in self.segment_sets.values_mut() {
            for s in segs.iter_mut() {
                *s = s.map(|n| map[n as usize]);
            }
        }
        for (n, _) in &mut self.spc {
            *n = map[*n as usize];
        }
    }

    /// Removes nodes that no element uses, keeping the order of the others, and remaps
    /// the sets and constraints.
    pub fn drop_unused_nodes(&mut self) {
        let mut used = vec![false; self.positions.len()];
        for conn in &self.elements {
            for &n in conn {
                used[n as usize] = true;
            }
        }
        let mut map = vec![u32::MAX; self.positions.len()];
        let mut next = 0u32;
        for (m, &u) in map.iter_mut().zip(&used) {
            if u {
                *m = next;
                next += 1;
            }
        }
        let mut k = used.iter();
        self.positions.retain(|_| *k.next().unwrap_or(&false));
        let mut k = used.iter();
        self.node_ids.retain(|_| *k.next().unwrap_or(&false));
        for nodes in self.node_sets.values_mut() {
            nodes.retain(|&n| used[n as usize]);
        }
        for segs in self.segment_sets.values_mut() {
            segs.retain(|s| s.iter().all(|&n| used[n as usize]));
        }
        self.spc.retain(|&(n, _)| used[n as usize]);
        self.remap_nodes(&map);
    }

    /// Axis-aligned bounding box of the nodes (m).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.positions {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        (lo, hi)
    }
}

fn cell(p: &[f64; 3], tol: f64) -> [i64; 3] {
    p.map(|c| (c / tol).floor() as i64)
}

/// Nearest existing node within `tol` (checks the 27 grid cells around `p`).
fn find_near(
    grid: &HashMap<[i64; 3], Vec<u32>>,
    pos: &[[f64; 3]],
    p: &[f64; 3],
    tol: f64,
) -> Option<u32> {
    let c = cell(p, tol);
    let mut best: Option<(f64, u32)> = None;
    for dx in -1..=1 {
        for dy in -1..=1 {
            for dz in -1..=1 {
                let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                    continue;
                };
                for &i in list {
                    let q = pos[i as usize];
                    let d2 = (0..3).map(|k| (q[k] - p[k]).powi(2)).sum::<f64>();
                    if d2 <= tol * tol && best.is_none_or(|(b, _)| d2 < b) {
                        best = Some((d2, i));
                    }
                }
            }
        }
    }
    best.map(|(_, i)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> Mesh {
        let positions = hex8::NATURAL.map(|c| c.map(|v| 0.5 * (v + 1.0))).to_vec();
        Mesh {
            node_ids: (1..=8).collect(),
            positions,
            elements: vec![[0, 1, 2, 3, 4, 5, 6, 7]],
            element_ids: vec![1],
            element_part: vec![0],
            ..Mesh::default()
        }
    }

    #[test]
    fn append_merges_coincident_nodes() {
        let mut a = unit_cube();
        let mut b = unit_cube();
        for p in &mut b.positions {
            p[0] += 1.0;
        }
        a.append(b, 1, "b", true, 1e-9);
        assert_eq!(a.positions.len(), 12);
        assert_eq!(a.boundary_faces().len(), 10);
        assert_eq!(a.element_part, vec![0, 1]);
    }

    #[test]
    fn boundary_faces_point_outwards() {
        let m = unit_cube();
        let faces = m.boundary_faces();
        assert_eq!(faces.len(), 6);
        for f in faces {
            let p = f.map(|n| m.positions[n as usize]);
            let d1: Vec<f64> = (0..3).map(|i| p[2][i] - p[0][i]).collect();
            let d2: Vec<f64> = (0..3).map(|i| p[3][i] - p[1][i]).collect();
            let n = [
                d1[1] * d2[2] - d1[2] * d2[1],
                d1[2] * d2[0] - d1[0] * d2[2],
                d1[0] * d2[1] - d1[1] * d2[0],
            ];
            let c: Vec<f64> = (0..3)
                .map(|i| p.iter().map(|q| q[i]).sum::<f64>() / 4.0 - 0.5)
                .collect();
            assert!(n[0] * c[0] + n[1] * c[1] + n[2] * c[2] > 0.0);
        }
    }
}
