//! The faces the structure offers its interfaces, and which of them take contact as the
//! hybrid zone turns elements into particles (docs/design.md, Coupling).
//!
//! Each interface gets the faces of its segment set. A penalty contact interface
//! (not bonded) whose set lies on elements of a part that can lose elements (a hybrid
//! part, or any part of a model with `fem.erosion`) also gets that part's *latent*
//! faces: every face between two elements of which at least one is of such a part,
//! once with each element's outward orientation. A latent face starts inside the
//! structure and takes no contact; it is uncovered, and takes contact, when the element
//! across it has gone (eroded or turned into particles) while its own element stands:
//! for plain erosion, what LS-DYNA's eroding contact does.
//! A face of the set goes away when every element it belongs to has gone. So the
//! contact surface follows the crater wall that conversions open, and the particles
//! they make meet the elements round the crater instead of passing into them.
//!
//! The coupler learns each face's state from the structure's report every step (the
//! faces whose state differs from their state at the start), so the surface holds no
//! state of its own: a restored model reports the surface of its restored elements.
use std::collections::{BTreeSet, HashMap};

use hvi_case::LoadedCase;
use hvi_case::coupling::Interface;

use crate::hex8;
use crate::solver::FemSolver;

/// Which elements decide a face's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Sides {
    /// A face of a segment set: it stands while any of its elements (one on the
    /// boundary, two inside) stands.
    Set { elements: [Option<u32>; 2] },
    /// A latent face: outward of `own`, uncovered when `across` has gone and `own`
    /// stands.
    Latent { own: u32, across: u32 },
}

/// The interface faces of a model, in the groups of the case's interfaces.
#[derive(Clone, Debug, Default)]
pub struct InterfaceSurface {
    /// Corner node indices, counter-clockwise seen from outside.
    faces: Vec<[u32; 4]>,
    sides: Vec<Sides>,
    /// Faces per group (one group per coupled segment set, in order).
    groups: Vec<u64>,
}

/// The sorted corner nodes of a face: the same for both of its orientations.
fn key(face: [u32; 4]) -> [u32; 4] {
    let mut k = face;
    k.sort_unstable();
    k
}

impl InterfaceSurface {
    /// The faces of the segment sets `sets` (in order; each already checked to exist),
    /// with the latent faces of the parts that can lose elements under the penalty
    /// contact interfaces among the first `loaded.case.interfaces.len()` of them.
    pub fn new(loaded: &LoadedCase, solver: &FemSolver, sets: &[String]) -> Self {
        let erodes = loaded
            .case
            .fem
            .as_ref()
            .and_then(|f| f.erosion.as_ref())
            .is_some_and(|e| e.plastic_strain.is_some() || e.on_spall);
        let conn = solver.element_nodes();
        let parts = solver.element_parts();
        let mut by_key: HashMap<[u32; 4], Vec<(u32, usize)>> =
            HashMap::with_capacity(conn.len() * 3);
        for (e, c) in conn.iter().enumerate() {
            for (local, f) in hex8::FACES.iter().enumerate() {
                by_key
                    .entry(key(f.map(|i| c[i])))
                    .or_default()
                    .push((e as u32, local));
            }
        }
        let mut surface = Self::default();
        for (i, name) in sets.iter().enumerate() {
            let set = solver.segment_set(name).unwrap_or_default();
            let start = surface.faces.len();
            let mut opening_parts = BTreeSet::new();
            for &face in set {
                let found = by_key
                    .get(&key(face))
                    .map(Vec::as_slice)
                    .unwrap_or_default();
                let mut elements = [None; 2];
                for (slot, &(e, _)) in elements.iter_mut().zip(found) {
                    *slot = Some(e);
                    let part = parts[e as usize] as usize;
                    if erodes || solver.part_is_hybrid(part) {
                        opening_parts.insert(part);
                    }
                }
                surface.faces.push(face);
                surface.sides.push(Sides::Set { elements });
            }
            let contact = matches!(
                loaded.case.interfaces.get(i),
                Some(Interface::Penalty(p)) if !p.bonded
            );
            if contact && !opening_parts.is_empty() {
                surface.add_latent(conn, parts, &by_key, &opening_parts);
            }
            surface.groups.push((surface.faces.len() - start) as u64);
        }
        surface
    }

    /// Appends the latent faces of the elements of `opening_parts` and their
    /// neighbours, in element order, then face order.
    fn add_latent(
        &mut self,
        conn: &[[u32; 8]],
        parts: &[u32],
        by_key: &HashMap<[u32; 4], Vec<(u32, usize)>>,
        opening_parts: &BTreeSet<usize>,
    ) {
        let opens = |e: u32| opening_parts.contains(&(parts[e as usize] as usize));
        for (e, c) in conn.iter().enumerate() {
            let own = e as u32;
            for f in hex8::FACES {
                let face = f.map(|i| c[i]);
                let Some(&[a, b]) = by_key.get(&key(face)).map(Vec::as_slice) else {
                    continue;
                };
                let across = if a.0 == own { b.0 } else { a.0 };
                if opens(own) || opens(across) {
                    self.faces.push(face);
                    self.sides.push(Sides::Latent { own, across });
                }
            }
        }
    }

    /// Corner nodes of every face, counter-clockwise seen from outside.
    pub fn faces(&self) -> &[[u32; 4]] {
        &self.faces
    }

    /// Faces per group.
    pub fn groups(&self) -> &[u64] {
        &self.groups
    }

    /// The indices of the latent faces (inside the structure at the start).
    pub fn latent(&self) -> Vec<u64> {
        self.indices(|s| matches!(s, Sides::Latent { .. }))
    }

    /// The indices of the faces whose state is not their start state, given which
    /// elements have gone: set faces all of whose elements have gone, latent faces
    /// uncovered.
    pub fn flipped(&self, gone: &[bool]) -> Vec<u64> {
        let gone = |e: u32| gone[e as usize];
        self.indices(|s| match *s {
            Sides::Set { elements } => {
                elements[0].is_some() && elements.iter().flatten().all(|&e| gone(e))
            }
            Sides::Latent { own, across } => gone(across) && !gone(own),
        })
    }

    fn indices(&self, pick: impl Fn(&Sides) -> bool) -> Vec<u64> {
        self.sides
            .iter()
            .enumerate()
            .filter(|(_, s)| pick(s))
            .map(|(f, _)| f as u64)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 × 1 × 2 Al plate (1 mm elements, x and z) with penalty contact on its top
    /// face; its part hybrid or not, the model with erosion or without.
    fn plate(hybrid: bool, erosion: bool) -> (LoadedCase, FemSolver) {
        let mut loaded = crate::testing::plate_case(
            &format!("surface-{hybrid}-{erosion}"),
            hybrid,
            [0.002, 0.001, 0.002],
            [2, 1, 2],
            "[[interfaces]]\ntype = \"penalty\"\nsph_parts = [\"debris\"]\nfe_segments = \"plate.zmax\"\n",
        );
        if !erosion && let Some(fem) = loaded.case.fem.as_mut() {
            fem.erosion = None;
        }
        let solver = FemSolver::new(&loaded, 1).expect("solver");
        (loaded, solver)
    }

    /// Centre and outward unit normal of a face (m).
    fn centre_and_normal(solver: &FemSolver, face: [u32; 4]) -> ([f64; 3], [f64; 3]) {
        let x = face.map(|n| solver.positions()[n as usize]);
        let centre = std::array::from_fn(|k| x.iter().map(|p| p[k]).sum::<f64>() / 4.0);
        let a: [f64; 3] = std::array::from_fn(|k| x[2][k] - x[0][k]);
        let b: [f64; 3] = std::array::from_fn(|k| x[3][k] - x[1][k]);
        let n = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        let len = n.iter().map(|c| c * c).sum::<f64>().sqrt();
        (centre, n.map(|c| c / len))
    }

    #[test]
    fn a_conversion_uncovers_the_faces_of_the_elements_round_it() {
        let (loaded, solver) = plate(true, true);
        let surface = InterfaceSurface::new(&loaded, &solver, &["plate.zmax".to_owned()]);
        let (plain_case, plain) = plate(false, true);
        let eroding = InterfaceSurface::new(&plain_case, &plain, &["plate.zmax".to_owned()]);
        assert_eq!(
            (eroding.faces(), eroding.latent()),
            (surface.faces(), surface.latent()),
            "a plainly eroding plate has the hybrid plate's latent faces"
        );
        // Two top faces; four inner faces, each once per side.
        assert_eq!(surface.groups(), &[10]);
        assert_eq!(surface.latent(), (2..10).collect::<Vec<u64>>());
        let gone = vec![false; solver.element_count()];
        assert!(surface.flipped(&gone).is_empty());
        // The top element at x < 1 mm goes.
        let top_left = (0..solver.element_count())
            .find(|&e| {
                let c = solver.element_reference_centroid(e);
                c[0] < 1e-3 && c[2] > 1e-3
            })
            .expect("element");
        let mut gone = gone;
        gone[top_left] = true;
        let mut seen: Vec<([f64; 3], [f64; 3])> = surface
            .flipped(&gone)
            .iter()
            .map(|&f| centre_and_normal(&solver, surface.faces()[f as usize]))
            .collect();
        seen.sort_by(|a, b| a.0.partial_cmp(&b.0).expect("finite"));
        let expected = [
            // The bottom element's top face, now open upwards.
            ([0.5e-3, 0.5e-3, 1e-3], [0.0, 0.0, 1.0]),
            // Its own top face, gone.
            ([0.5e-3, 0.5e-3, 2e-3], [0.0, 0.0, 1.0]),
            // The other top element's side, now facing the hole (−x).
            ([1e-3, 0.5e-3, 1.5e-3], [-1.0, 0.0, 0.0]),
        ];
        assert_eq!(seen.len(), expected.len(), "{seen:?}");
        for ((c, n), (ce, ne)) in seen.iter().zip(&expected) {
            for k in 0..3 {
                assert!((c[k] - ce[k]).abs() < 1e-12, "{seen:?}");
                assert!((n[k] - ne[k]).abs() < 1e-12, "{seen:?}");
            }
        }
        // Both top elements gone: the inner side between them is no one's surface.
        let top_right = (0..solver.element_count())
            .find(|&e| {
                let c = solver.element_reference_centroid(e);
                c[0] > 1e-3 && c[2] > 1e-3
            })
            .expect("element");
        gone[top_right] = true;
        let flipped = surface.flipped(&gone);
        assert_eq!(
            flipped.len(),
            4,
            "both top faces gone, both bottom tops open"
        );
    }

    #[test]
    fn a_plate_that_cannot_lose_elements_has_no_latent_faces() {
        let (loaded, solver) = plate(false, false);
        let surface = InterfaceSurface::new(&loaded, &solver, &["plate.zmax".to_owned()]);
        assert_eq!(surface.groups(), &[2]);
        assert!(surface.latent().is_empty());
    }
}
