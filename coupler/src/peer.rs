//! The peer comparison (`coupler peer-metrics`): the metrics of a debris-cloud case
//! measured on another code's final particles, by the same definitions and the same
//! code as this project's own runs (docs/reference.md, "Metric definitions").
//!
//! The peer is LAMMPS with its Smooth Mach Dynamics package (MACHDYN), whose
//! updated-Lagrangian SPH input for the Sibeaud impact writes its last state as a text
//! dump (`write_dump all custom FILE id type mass x y z vx vy vz`). This module reads
//! that dump, maps the peer's atom types onto the case's parts, and hands the particles
//! to [`hvi_analysis::measurement::Measurement`] exactly as a run of ours would at its
//! measurement time. `scripts/peer-lammps.sh` runs both codes and this comparison.
//!
//! What differs from one of our runs, and how it is handled:
//! - the peer models the full plate (no symmetry planes), so the model's share of the
//!   full plane is 1 rather than the case's ¼;
//! - the dump carries no smoothing length or density: each particle gets the case's
//!   h = `h_factor` · spacing of its part (the peer's kernel radius 2.4 l0 is the same
//!   support, 2h, at l0 = spacing) and its material's reference density; the metrics
//!   of a debris cloud read positions, velocities, masses and parts, and h only to link
//!   neighbouring particles into pieces.
use std::path::{Path, PathBuf};

use hvi_analysis::ParticleView;
use hvi_analysis::measurement::Measurement;
use hvi_analysis::report::MetricsReport;
use hvi_case::LoadedCase;

/// A dump or a mapping that cannot be used; displays as one line naming the file and,
/// where there is one, the line.
#[derive(Debug, thiserror::Error)]
pub enum PeerError {
    /// The dump cannot be read.
    #[error("{file}: cannot read the peer's dump: {source}")]
    Io {
        /// The dump file.
        file: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// The dump's text is not a LAMMPS custom dump with the columns needed.
    #[error("{file}:{line}: {message}")]
    Format {
        /// The dump file.
        file: PathBuf,
        /// Line number (1-based).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The case cannot be measured this way.
    #[error("{0}")]
    Case(String),
}

/// The particles of a peer's dump (structure of arrays, SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PeerParticles {
    /// The peer's atom id.
    pub id: Vec<u32>,
    /// The peer's atom type (1-based, as LAMMPS numbers them).
    pub atom_type: Vec<u32>,
    /// Mass (kg).
    pub mass: Vec<f64>,
    /// Position (m).
    pub position: Vec<[f64; 3]>,
    /// Velocity (m/s).
    pub velocity: Vec<[f64; 3]>,
}

/// Columns a dump must carry, in the order [`PeerParticles`] reads them.
const COLUMNS: [&str; 9] = ["id", "type", "mass", "x", "y", "z", "vx", "vy", "vz"];

/// Reads a LAMMPS text dump (one snapshot; the last one if there are several).
pub fn read_lammps_dump(file: &Path) -> Result<PeerParticles, PeerError> {
    let text = std::fs::read_to_string(file).map_err(|source| PeerError::Io {
        file: file.to_owned(),
        source,
    })?;
    parse_lammps_dump(file, &text)
}

/// [`read_lammps_dump`] on text already in memory; `file` names it in errors.
pub fn parse_lammps_dump(file: &Path, text: &str) -> Result<PeerParticles, PeerError> {
    let error = |line: usize, message: String| PeerError::Format {
        file: file.to_owned(),
        line,
        message,
    };
    let lines: Vec<&str> = text.lines().collect();
    let header = lines
        .iter()
        .rposition(|l| l.starts_with("ITEM: ATOMS"))
        .ok_or_else(|| error(1, "no `ITEM: ATOMS` section".to_owned()))?;
    let names: Vec<&str> = lines[header].split_whitespace().skip(2).collect();
    let mut column = [0usize; COLUMNS.len()];
    for (slot, wanted) in column.iter_mut().zip(COLUMNS) {
        *slot = names.iter().position(|n| *n == wanted).ok_or_else(|| {
            error(
                header + 1,
                format!("the atoms section has no `{wanted}` column (columns: {names:?})"),
            )
        })?;
    }
    let count = lines[..header]
        .iter()
        .rposition(|l| l.starts_with("ITEM: NUMBER OF ATOMS"))
        .and_then(|k| lines.get(k + 1).map(|l| (k + 2, l.trim())))
        .map(|(line, n)| {
            n.parse::<usize>()
                .map_err(|_| error(line, format!("atom count `{n}` is not a whole number")))
        })
        .transpose()?;
    let mut particles = PeerParticles::default();
    for (k, line) in lines.iter().enumerate().skip(header + 1) {
        if line.starts_with("ITEM:") {
            break;
        }
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split_whitespace().collect();
        let value = |c: usize| -> Result<f64, PeerError> {
            let index = column[c];
            let field = fields.get(index).ok_or_else(|| {
                error(
                    k + 1,
                    format!("{} fields, column `{}` missing", fields.len(), COLUMNS[c]),
                )
            })?;
            field
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    error(
                        k + 1,
                        format!("`{}` = `{field}` is not a finite number", COLUMNS[c]),
                    )
                })
        };
        let whole = |c: usize| -> Result<u32, PeerError> {
            let v = value(c)?;
            if v < 0.0 || v.fract() != 0.0 || v > f64::from(u32::MAX) {
                return Err(error(
                    k + 1,
                    format!("`{}` = {v} is not a whole number", COLUMNS[c]),
                ));
            }
            Ok(v as u32)
        };
        particles.id.push(whole(0)?);
        particles.atom_type.push(whole(1)?);
        particles.mass.push(value(2)?);
        particles.position.push([value(3)?, value(4)?, value(5)?]);
        particles.velocity.push([value(6)?, value(7)?, value(8)?]);
    }
    if let Some(n) = count
        && n != particles.id.len()
    {
        return Err(error(
            header + 1,
            format!(
                "the header says {n} atoms, the section holds {}",
                particles.id.len()
            ),
        ));
    }
    if particles.id.is_empty() {
        return Err(error(header + 1, "the atoms section is empty".to_owned()));
    }
    Ok(particles)
}

/// The case's metrics measured on the peer's particles at `time` (s): the peer's atom
/// type `t` is the case's part `parts[t - 1]`, given by name. Returns a report with the
/// case's references and the errors against them, as one of our runs writes it.
pub fn peer_metrics(
    case: &LoadedCase,
    peer: &PeerParticles,
    parts: &[String],
    time: f64,
) -> Result<MetricsReport, PeerError> {
    let part_of_type: Vec<u16> = parts
        .iter()
        .map(|name| {
            case.part_index(name)
                .map(|i| i as u16)
                .ok_or_else(|| PeerError::Case(format!("the case has no part `{name}`")))
        })
        .collect::<Result<_, _>>()?;
    let part: Vec<u16> = peer
        .atom_type
        .iter()
        .map(|&t| {
            part_of_type
                .get((t as usize).wrapping_sub(1))
                .copied()
                .ok_or_else(|| {
                    PeerError::Case(format!(
                        "atom type {t} has no part: --parts names {} part(s)",
                        parts.len()
                    ))
                })
        })
        .collect::<Result<_, _>>()?;
    let h_factor = case.case.sph.h_factor;
    let smoothing_length: Vec<f64> = part
        .iter()
        .map(|&p| h_factor * case.part_spacing(p as usize))
        .collect();
    let density: Vec<f64> = part
        .iter()
        .map(|&p| case.material_of(p as usize).density)
        .collect();
    let n = peer.id.len();
    let zeros = vec![0.0; n];
    let failed = vec![false; n];
    let view = ParticleView {
        time,
        id: &peer.id,
        part: &part,
        position: &peer.position,
        velocity: &peer.velocity,
        mass: &peer.mass,
        density: &density,
        smoothing_length: &smoothing_length,
        pressure: &zeros,
        von_mises: &zeros,
        plastic_strain: &zeros,
        internal_energy: &zeros,
        temperature: &zeros,
        damage: &zeros,
        failed: &failed,
    };
    let (mut measurement, _contact) =
        Measurement::new(case, &view).map_err(|e| PeerError::Case(e.to_string()))?;
    match &mut measurement {
        Measurement::Debris { fraction, .. } => *fraction = 1.0,
        _ => {
            return Err(PeerError::Case(format!(
                "case `{}`: the peer comparison measures debris-cloud cases only",
                case.case.name
            )));
        }
    }
    measurement.at_measure_time(&view);
    let mut report = MetricsReport::new(
        format!("{} (peer)", case.case.name),
        case.resolution.clone().unwrap_or_default(),
    );
    report.particles = n;
    let metrics = measurement.finish(&mut report);
    report.set_metrics(metrics, case.case.reference.clone());
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DUMP: &str = "ITEM: TIMESTEP\n960\nITEM: NUMBER OF ATOMS\n2\n\
ITEM: BOX BOUNDS sm sm sm\n-1 1\n-1 1\n-1 1\n\
ITEM: ATOMS id type mass x y z vx vy vz\n\
1 1 3.4e-07 0.00025 0.00025 0.00025 0 0 10\n\
2 2 3.4e-07 0 0 0.05 0 0 4800\n";

    #[test]
    fn a_custom_dump_reads_into_si_arrays() {
        let p = parse_lammps_dump(Path::new("final.dump"), DUMP).unwrap();
        assert_eq!(p.id, vec![1, 2]);
        assert_eq!(p.atom_type, vec![1, 2]);
        assert_eq!(p.position[1], [0.0, 0.0, 0.05]);
        assert_eq!(p.velocity[1][2], 4800.0);
        assert_eq!(p.mass[0], 3.4e-7);
    }

    /// A synthetic Sibeaud state: the plate (type 1) on its lattice with a 20 mm hole,
    /// and a cloud (type 2) whose leading particles sit at z = 50 mm moving at 4.8
    /// km/s. The peer's metrics must read the geometry back: a cloud 48 mm long behind
    /// the 2 mm plate, a 4.8 km/s front and a hole of about 20 mm.
    #[test]
    fn the_peer_metrics_read_a_synthetic_cloud_and_hole_back() {
        let case_file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/sibeaud-sph.toml");
        let case = hvi_case::load(&case_file, Some("coarse"), &[]).unwrap();
        let spacing = case.part_spacing(1);
        let mass = 2700.0 * spacing.powi(3);
        let mut p = PeerParticles::default();
        let mut push = |t: u32, x: [f64; 3], v: [f64; 3]| {
            p.id.push(p.id.len() as u32 + 1);
            p.atom_type.push(t);
            p.mass.push(mass);
            p.position.push(x);
            p.velocity.push(v);
        };
        let half = 40;
        for i in -half..half {
            for j in -half..half {
                let (x, y) = ((i as f64 + 0.5) * spacing, (j as f64 + 0.5) * spacing);
                if x.hypot(y) < 10.0e-3 {
                    continue;
                }
                for k in 0..4 {
                    push(1, [x, y, (k as f64 + 0.5) * spacing], [0.0; 3]);
                }
            }
        }
        for k in 0..2000 {
            let angle = k as f64 * 2.399_963;
            let r = 1.0e-3 * ((k % 10) as f64);
            let z = 0.050 - 1.0e-5 * (k % 7) as f64;
            push(2, [r * angle.cos(), r * angle.sin(), z], [0.0, 0.0, 4800.0]);
        }
        let parts = ["plate".to_owned(), "projectile".to_owned()];
        let report = peer_metrics(&case, &p, &parts, 16.0e-6).unwrap();
        let m = &report.metrics;
        let length = m["debris_cloud_length_mm"];
        assert!((length - 48.0).abs() < 0.1, "length {length} mm");
        let front = m["debris_cloud_front_velocity_km_s"];
        assert!((front - 4.8).abs() < 1e-9, "front {front} km/s");
        let hole = m["crater_diameter_mm"];
        assert!((hole - 20.0).abs() < 2.0 * spacing * 1e3, "hole {hole} mm");
        assert!(report.error_pct.contains_key("debris_cloud_length_mm"));
        let e = peer_metrics(&case, &p, &parts[..1], 16.0e-6).unwrap_err();
        assert!(e.to_string().contains("atom type 2"), "{e}");
    }

    #[test]
    fn a_bad_dump_names_its_file_and_line() {
        let missing = DUMP.replace(" vz\n", "\n");
        let e = parse_lammps_dump(Path::new("a.dump"), &missing).unwrap_err();
        assert!(e.to_string().starts_with("a.dump:9: "), "{e}");
        assert!(e.to_string().contains("`vz`"), "{e}");
        let bad = DUMP.replace("4800", "fast");
        let e = parse_lammps_dump(Path::new("a.dump"), &bad).unwrap_err();
        assert!(e.to_string().starts_with("a.dump:11: "), "{e}");
        let short = DUMP.replace("\n2\nITEM: BOX", "\n3\nITEM: BOX");
        let e = parse_lammps_dump(Path::new("a.dump"), &short).unwrap_err();
        assert!(e.to_string().contains("says 3 atoms"), "{e}");
        let e = parse_lammps_dump(Path::new("a.dump"), "hello\n").unwrap_err();
        assert!(e.to_string().contains("ITEM: ATOMS"), "{e}");
    }
}
