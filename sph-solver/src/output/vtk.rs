//! Particle frames as VTK XML PolyData (`.vtp`) and a ParaView `.pvd` collection.
//!
//! Format: ASCII data arrays (the workspace has no base64 crate for the `binary`
//! format; ASCII is what every VTK reader accepts, at about 3× the size). Points are
//! vertices (one `Verts` cell per particle). Point data: `part_id` (UInt16),
//! `particle_id` (UInt32), `velocity` (3 × Float64, m/s), `pressure` (Pa), `von_mises`
//! (Pa), `plastic_strain` (–), `density` (kg/m³), `smoothing_length` (m),
//! `temperature` (K), `internal_energy` (J/kg), `mass` (kg), `damage` (–, ductile
//! damage, 1 at failure), `failed` (UInt8, 1 = spalled or failed by damage). Field values carry 7 significant digits, positions 10.
//!
//! VTK's ASCII reader cannot parse `nan` or `inf`: a non-finite value is written as 0
//! and counted in [`FrameSummary::nonfinite_values`] so the caller can warn.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use hvi_analysis::ParticleView;

use super::{OutputError, write_atomic};

/// What one frame holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FrameSummary {
    /// The `.vtp` file written.
    pub path: PathBuf,
    /// Points (particles) in the frame.
    pub points: usize,
    /// NaN or infinite values replaced by 0.
    pub nonfinite_values: usize,
}

struct Vtp<W: Write> {
    out: W,
    nonfinite: usize,
}

impl<W: Write> Vtp<W> {
    fn float(&mut self, x: f64, digits: usize) -> std::io::Result<()> {
        if x.is_finite() {
            write!(self.out, "{x:.digits$e}")
        } else {
            self.nonfinite += 1;
            self.out.write_all(b"0")
        }
    }

    fn scalars(&mut self, name: &str, values: &[f64]) -> std::io::Result<()> {
        writeln!(
            self.out,
            r#"        <DataArray type="Float64" Name="{name}" format="ascii">"#
        )?;
        for (i, &v) in values.iter().enumerate() {
            self.float(v, 6)?;
            self.out.write_all(if i % 8 == 7 { b"\n" } else { b" " })?;
        }
        writeln!(self.out, "\n        </DataArray>")
    }

    fn vectors(
        &mut self,
        name: Option<&str>,
        values: &[[f64; 3]],
        digits: usize,
    ) -> std::io::Result<()> {
        let name = name.map(|n| format!(r#" Name="{n}""#)).unwrap_or_default();
        writeln!(
            self.out,
            r#"        <DataArray type="Float64"{name} NumberOfComponents="3" format="ascii">"#
        )?;
        for v in values {
            for (k, &c) in v.iter().enumerate() {
                self.float(c, digits)?;
                self.out.write_all(if k == 2 { b"\n" } else { b" " })?;
            }
        }
        writeln!(self.out, "        </DataArray>")
    }

    fn integers<T: std::fmt::Display>(
        &mut self,
        ty: &str,
        name: &str,
        values: impl Iterator<Item = T>,
    ) -> std::io::Result<()> {
        writeln!(
            self.out,
            r#"        <DataArray type="{ty}" Name="{name}" format="ascii">"#
        )?;
        for (i, v) in values.enumerate() {
            write!(self.out, "{v}")?;
            self.out
                .write_all(if i % 16 == 15 { b"\n" } else { b" " })?;
        }
        writeln!(self.out, "\n        </DataArray>")
    }

    fn frame(&mut self, view: &ParticleView) -> std::io::Result<()> {
        let n = view.len();
        writeln!(self.out, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            self.out,
            r#"<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
        )?;
        writeln!(self.out, "  <PolyData>")?;
        writeln!(self.out, "    <FieldData>")?;
        writeln!(
            self.out,
            r#"      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">{:e}</DataArray>"#,
            if view.time.is_finite() {
                view.time
            } else {
                0.0
            }
        )?;
        writeln!(self.out, "    </FieldData>")?;
        writeln!(
            self.out,
            r#"    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">"#
        )?;
        writeln!(
            self.out,
            r#"      <PointData Scalars="pressure" Vectors="velocity">"#
        )?;
        self.integers("UInt16", "part_id", view.part.iter())?;
        self.integers("UInt32", "particle_id", view.id.iter())?;
        self.vectors(Some("velocity"), view.velocity, 6)?;
        self.scalars("pressure", view.pressure)?;
        self.scalars("von_mises", view.von_mises)?;
        self.scalars("plastic_strain", view.plastic_strain)?;
        self.scalars("density", view.density)?;
        self.scalars("smoothing_length", view.smoothing_length)?;
        self.scalars("temperature", view.temperature)?;
        self.scalars("internal_energy", view.internal_energy)?;
        self.scalars("mass", view.mass)?;
        self.scalars("damage", view.damage)?;
        self.integers("UInt8", "failed", view.failed.iter().map(|&f| u8::from(f)))?;
        writeln!(self.out, "      </PointData>")?;
        writeln!(self.out, "      <Points>")?;
        self.vectors(None, view.position, 9)?;
        writeln!(self.out, "      </Points>")?;
        writeln!(self.out, "      <Verts>")?;
        self.integers("Int64", "connectivity", 0..n)?;
        self.integers("Int64", "offsets", 1..=n)?;
        writeln!(self.out, "      </Verts>")?;
        writeln!(self.out, "    </Piece>")?;
        writeln!(self.out, "  </PolyData>")?;
        writeln!(self.out, "</VTKFile>")?;
        self.out.flush()
    }
}

/// Writes one frame of particles to `path` (through a temporary file and a rename).
pub fn write_vtp(path: &Path, view: &ParticleView) -> Result<FrameSummary, OutputError> {
    let lens = [
        view.id.len(),
        view.part.len(),
        view.position.len(),
        view.velocity.len(),
        view.density.len(),
        view.smoothing_length.len(),
        view.pressure.len(),
        view.von_mises.len(),
        view.plastic_strain.len(),
        view.internal_energy.len(),
        view.temperature.len(),
        view.damage.len(),
        view.failed.len(),
    ];
    if lens.iter().any(|&l| l != view.len()) {
        return Err(OutputError::Invalid {
            path: path.to_owned(),
            message: format!(
                "particle view fields differ in length ({} masses, {lens:?})",
                view.len()
            ),
        });
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let file = File::create(&tmp).map_err(|e| OutputError::io(&tmp, e))?;
    let mut vtp = Vtp {
        out: BufWriter::with_capacity(1 << 20, file),
        nonfinite: 0,
    };
    vtp.frame(view).map_err(|e| OutputError::io(&tmp, e))?;
    let nonfinite = vtp.nonfinite;
    drop(vtp);
    std::fs::rename(&tmp, path).map_err(|e| OutputError::io(path, e))?;
    Ok(FrameSummary {
        path: path.to_owned(),
        points: view.len(),
        nonfinite_values: nonfinite,
    })
}

/// A series of frames `PREFIX_NNNN.vtp` in one folder with a `PREFIX.pvd` collection,
/// rewritten after every frame so an interrupted run still has a valid series.
#[derive(Debug)]
pub struct ParaviewSeries {
    dir: PathBuf,
    prefix: String,
    /// (time, file name) of every frame written.
    frames: Vec<(f64, String)>,
}

impl ParaviewSeries {
    /// A `particles_NNNN.vtp` / `particles.pvd` series in `dir` (created if missing). An
    /// empty `particles.pvd` is written at once.
    pub fn create(dir: impl Into<PathBuf>) -> Result<Self, OutputError> {
        Self::with_prefix(dir, "particles")
    }

    /// As [`create`](Self::create) with another file prefix.
    pub fn with_prefix(dir: impl Into<PathBuf>, prefix: &str) -> Result<Self, OutputError> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| OutputError::io(&dir, e))?;
        let series = Self {
            dir,
            prefix: prefix.to_owned(),
            frames: Vec::new(),
        };
        series.write_pvd()?;
        Ok(series)
    }

    /// Path of the `.pvd` collection.
    pub fn pvd_path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.prefix))
    }

    /// Number of frames written.
    pub fn frames(&self) -> usize {
        self.frames.len()
    }

    /// (time, file name) of every frame written, for a checkpoint.
    pub fn frame_list(&self) -> &[(f64, String)] {
        &self.frames
    }

    /// Continues the series in `dir` from a checkpoint taken after `frames` were
    /// written into `from`: copies those frames over when `from` is another folder and
    /// rewrites the `.pvd` with them; later frames are written anew.
    pub fn resume(
        dir: impl Into<PathBuf>,
        prefix: &str,
        from: &Path,
        frames: Vec<(f64, String)>,
    ) -> Result<Self, OutputError> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| OutputError::io(&dir, e))?;
        for (_, name) in &frames {
            hvi_protocol::checkpoint::carry_file(&from.join(name), &dir.join(name))?;
        }
        let series = Self {
            dir,
            prefix: prefix.to_owned(),
            frames,
        };
        series.write_pvd()?;
        Ok(series)
    }

    /// Writes the next frame (`view.time` is its time value) and rewrites the `.pvd`.
    pub fn write_frame(&mut self, view: &ParticleView) -> Result<FrameSummary, OutputError> {
        let name = format!("{}_{:04}.vtp", self.prefix, self.frames.len());
        let summary = write_vtp(&self.dir.join(&name), view)?;
        self.frames.push((view.time, name));
        self.write_pvd()?;
        Ok(summary)
    }

    fn write_pvd(&self) -> Result<(), OutputError> {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, file) in &self.frames {
            let t = if t.is_finite() { *t } else { 0.0 };
            s.push_str(&format!(
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{file}\"/>\n"
            ));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&self.pvd_path(), s.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;
    use crate::output::test_support::Particles;

    /// Checks that tags nest properly; returns the opening tags in order.
    fn check_xml(text: &str) -> Vec<String> {
        let mut stack: Vec<String> = Vec::new();
        let mut opened = Vec::new();
        let mut rest = text;
        while let Some(start) = rest.find('<') {
            let end = rest[start..].find('>').expect("unterminated tag") + start;
            let tag = &rest[start + 1..end];
            rest = &rest[end + 1..];
            if tag.starts_with('?') {
                continue;
            }
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(
                    stack.pop().as_deref(),
                    Some(name.trim()),
                    "mismatched </{name}>"
                );
            } else {
                let name = tag
                    .split_whitespace()
                    .next()
                    .unwrap()
                    .trim_end_matches('/')
                    .to_owned();
                opened.push(name.clone());
                if !tag.ends_with('/') {
                    stack.push(name);
                }
            }
        }
        assert!(stack.is_empty(), "unclosed {stack:?}");
        opened
    }

    /// The text between `<DataArray … Name="NAME" …>` (or the Points array) and its end.
    fn array<'a>(text: &'a str, marker: &str) -> &'a str {
        let start = text.find(marker).unwrap_or_else(|| panic!("no {marker}"));
        let mut body = &text[start..];
        if !marker.contains("Name=") {
            body = &body[body.find("<DataArray").unwrap()..];
        }
        let open = body.find('>').unwrap() + 1;
        let close = body.find("</DataArray>").unwrap();
        &body[open..close]
    }

    fn attr(text: &str, name: &str) -> String {
        let key = format!("{name}=\"");
        let i = text.find(&key).unwrap() + key.len();
        text[i..].split('"').next().unwrap().to_owned()
    }

    fn sample(n: usize, t: f64) -> Particles {
        let mut p = Particles {
            time: t,
            ..Default::default()
        };
        for i in 0..n {
            let x = i as f64 * 1e-4;
            p.push(
                (i % 3) as u16,
                [x, 2.0 * x, -x],
                [1.0, 2.0, 3.0e3],
                1e-9,
                1.2e-4,
            );
            *p.pressure.last_mut().unwrap() = 1e9 * i as f64;
        }
        p
    }

    #[test]
    fn vtp_is_well_formed_and_parses_back() {
        let dir = test_dir("vtp");
        let mut p = sample(37, 1.5e-6);
        p.failed[4] = true;
        p.temperature[5] = f64::NAN;
        let path = dir.join("one.vtp");
        let s = write_vtp(&path, &p.view()).unwrap();
        assert_eq!(s.points, 37);
        assert_eq!(s.nonfinite_values, 1);
        let text = std::fs::read_to_string(&path).unwrap();
        let tags = check_xml(&text);
        assert_eq!(tags[0], "VTKFile");
        assert_eq!(attr(&text, "NumberOfPoints"), "37");
        let points: Vec<f64> = array(&text, "<Points>")
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(points.len(), 3 * 37);
        assert!((points[3 * 10 + 1] - 2e-3).abs() < 1e-12);
        for name in [
            "part_id",
            "particle_id",
            "velocity",
            "pressure",
            "von_mises",
            "plastic_strain",
            "density",
            "smoothing_length",
            "temperature",
            "internal_energy",
            "damage",
            "failed",
        ] {
            let values: Vec<f64> = array(&text, &format!("Name=\"{name}\""))
                .split_whitespace()
                .map(|v| v.parse().unwrap())
                .collect();
            let comps = if name == "velocity" { 3 } else { 1 };
            assert_eq!(values.len(), comps * 37, "{name}");
            if name == "failed" {
                assert_eq!(values[4], 1.0);
                assert_eq!(values[3], 0.0);
            }
            if name == "pressure" {
                assert!((values[36] - 36e9).abs() < 1e3);
            }
        }
        let offsets = array(&text, "Name=\"offsets\"").split_whitespace().count();
        assert_eq!(offsets, 37);
        assert!(!dir.join(".one.vtp.tmp").exists());
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn empty_frame_is_valid() {
        let dir = test_dir("vtp-empty");
        let p = Particles::default();
        write_vtp(&dir.join("e.vtp"), &p.view()).unwrap();
        let text = std::fs::read_to_string(dir.join("e.vtp")).unwrap();
        check_xml(&text);
        assert_eq!(attr(&text, "NumberOfPoints"), "0");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn mismatched_view_is_an_error_naming_the_path() {
        let dir = test_dir("vtp-bad");
        let mut p = sample(3, 0.0);
        p.pressure.pop();
        let e = write_vtp(&dir.join("bad.vtp"), &p.view()).unwrap_err();
        assert!(e.to_string().contains("bad.vtp"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn series_keeps_pvd_up_to_date() {
        let dir = test_dir("series");
        let mut s = ParaviewSeries::create(dir.join("frames")).unwrap();
        let pvd = s.pvd_path();
        assert!(check_xml(&std::fs::read_to_string(&pvd).unwrap()).contains(&"Collection".into()));
        for k in 0..3 {
            s.write_frame(&sample(5 + k, k as f64 * 1e-6).view())
                .unwrap();
            let text = std::fs::read_to_string(&pvd).unwrap();
            let tags = check_xml(&text);
            assert_eq!(tags.iter().filter(|t| *t == "DataSet").count(), k + 1);
        }
        assert_eq!(s.frames(), 3);
        let text = std::fs::read_to_string(&pvd).unwrap();
        for k in 0..3 {
            let file = format!("particles_{k:04}.vtp");
            assert!(text.contains(&format!("file=\"{file}\"")));
            assert!(dir.join("frames").join(&file).exists());
        }
        assert!(text.contains("timestep=\"2e-6\""), "{text}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn unwritable_folder_is_an_error_naming_the_path() {
        let dir = test_dir("series-bad");
        let file = dir.join("not-a-folder");
        std::fs::write(&file, b"x").unwrap();
        let e = ParaviewSeries::create(file.join("sub")).unwrap_err();
        assert!(e.path().ends_with("sub"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
