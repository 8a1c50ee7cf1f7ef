//! What a run of a loaded case will hold and write, computed from the case alone in
//! microseconds, before anything is allocated: particles ([`crate::lattice`]), FE
//! elements and nodes (from the generated meshes' element counts, or the mesh file's
//! size), frames, and from those the peak memory and the disk the outputs take.
//! `coupler check` prints these and, with `coupler run`, refuses a case that does not
//! fit the machine (`hvi_cli::budget`).
//!
//! The per-item byte counts are fits to peak resident memory and output sizes measured
//! with `/usr/bin/time -v` (docs/bench/memory.md): the estimate is meant to lie within a
//! factor of two of the measured peak.
use std::path::Path;

use crate::LoadedCase;
use crate::fem::{MeshSource, Sector};

/// Resident memory of the process before any model is built (B): the binary, its
/// libraries, thread stacks and the plots. Measured peak of the smallest FE run (560
/// elements): 15.6 MB.
pub const BASE_BYTES: f64 = 12.0e6;
/// Peak memory per SPH particle (B): the fields, the cell lists, the packed neighbour
/// data and a neighbour list of about 60. Fit to the measured peaks of sibeaud-sph at
/// 23 556, 188 388 and 1 507 024 particles (1 340 to 1 380 B each measured, symmetry
/// ghosts included; docs/bench/memory.md).
pub const BYTES_PER_PARTICLE: f64 = 1200.0;
/// Peak memory per hexahedral FE element (B): connectivity, material state at the
/// integration point, hourglass and stress history. Fit to flyer-plate-fe at 560 and
/// 224 000 elements.
pub const BYTES_PER_ELEMENT: f64 = 900.0;
/// Peak memory per FE node (B): positions, velocities, forces, masses.
pub const BYTES_PER_NODE: f64 = 200.0;
/// Output bytes per particle per frame (B): the ParaView frame's fields (measured
/// 200 B on sibeaud-sph).
pub const FRAME_BYTES_PER_PARTICLE: f64 = 200.0;
/// Output bytes per FE element per frame (B), nodes included (measured 163 B on
/// flyer-plate-fe at 224 000 elements).
pub const FRAME_BYTES_PER_ELEMENT: f64 = 170.0;
/// Mesh-file bytes per element assumed for a mesh file (B): a keyword deck's element
/// and node lines take 80 to 150 bytes an element, so this over-counts a little.
const FILE_BYTES_PER_ELEMENT: f64 = 64.0;
/// Frames a run may write at most (`time.end / time.output_interval`); more is a unit
/// slip (the shipped cases write 4 to 60).
pub const MAX_FRAMES: f64 = 10_000.0;
/// History rows a run may write at most (`time.end / time.history_interval`).
pub const MAX_HISTORY_ROWS: f64 = 1.0e7;

/// Counts and bytes of one run (floats: absurd inputs give absurd numbers, not
/// overflow).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sizes {
    /// SPH particles at the start, symmetry ghosts excluded.
    pub particles: f64,
    /// FE elements.
    pub elements: f64,
    /// FE nodes.
    pub nodes: f64,
    /// Frames written: one at t = 0 and one every `time.output_interval` to the end.
    pub frames: f64,
    /// Estimated peak resident memory (B).
    pub memory_bytes: f64,
    /// Estimated size of the outputs (B).
    pub disk_bytes: f64,
}

/// Elements and nodes of one generated or file mesh.
fn mesh_counts(mesh: &MeshSource, dir: &Path) -> (f64, f64) {
    match mesh {
        MeshSource::Box { elements, .. } => {
            let e = elements.map(|n| n as f64);
            (
                e[0] * e[1] * e[2],
                (e[0] + 1.0) * (e[1] + 1.0) * (e[2] + 1.0),
            )
        }
        MeshSource::Cylinder {
            elements_square,
            elements_radial,
            elements_axial,
            sector,
            ..
        } => {
            let (square, radial, axial) = (
                *elements_square as f64,
                *elements_radial as f64,
                *elements_axial as f64,
            );
            // Per quarter: the square block and the ring around its two outer sides.
            let quarters = match sector {
                Sector::Full => 4.0,
                Sector::Quarter => 1.0,
            };
            let section = quarters * (square * square + 2.0 * square * radial);
            (section * axial, section * (axial + 1.0))
        }
        MeshSource::File { path } => {
            let bytes = std::fs::metadata(dir.join(path)).map_or(0.0, |m| m.len() as f64);
            let elements = bytes / FILE_BYTES_PER_ELEMENT;
            (elements, elements)
        }
    }
}

impl Sizes {
    /// The sizes of a run of `loaded`.
    pub fn of(loaded: &LoadedCase) -> Self {
        let case = &loaded.case;
        let particles: f64 = case
            .parts
            .iter()
            .map(|p| {
                let dx = p.spacing.or(case.sph.spacing).unwrap_or(f64::NAN);
                crate::lattice::count(&p.shape, dx, &case.symmetry).points
            })
            .fold(0.0, |a, b| a + b);
        let dir = loaded.path.parent().unwrap_or(Path::new(""));
        let (elements, nodes) = case
            .fem
            .iter()
            .flat_map(|f| &f.parts)
            .map(|p| mesh_counts(&p.mesh, dir))
            .fold((0.0, 0.0), |(e, n), (de, dn)| (e + de, n + dn));
        let frames = (case.time.end / case.time.output_interval).floor() + 1.0;
        // Mirror ghosts across the symmetry planes add up to a third of the particles.
        let ghosts = if case.symmetry.is_empty() { 1.0 } else { 1.3 };
        let memory_bytes = BASE_BYTES
            + particles * ghosts * BYTES_PER_PARTICLE
            + elements * BYTES_PER_ELEMENT
            + nodes * BYTES_PER_NODE;
        let disk_bytes =
            frames * (particles * FRAME_BYTES_PER_PARTICLE + elements * FRAME_BYTES_PER_ELEMENT);
        Self {
            particles,
            elements,
            nodes,
            frames,
            memory_bytes,
            disk_bytes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_mesh_counts_cells_and_corners() {
        let mesh = MeshSource::Box {
            min: [0.0; 3],
            max: [1.0; 3],
            elements: [2, 3, 4],
            grading: [1.0; 3],
            opening: None,
        };
        assert_eq!(mesh_counts(&mesh, Path::new("")), (24.0, 60.0));
        let huge = MeshSource::Box {
            min: [0.0; 3],
            max: [1.0; 3],
            elements: [100_000; 3],
            grading: [1.0; 3],
            opening: None,
        };
        assert_eq!(mesh_counts(&huge, Path::new("")).0, 1e15);
    }
}
