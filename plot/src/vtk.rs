//! Readers of the run's ParaView files: `.pvd` collections and ASCII VTK XML frames,
//! PolyData (`particles_NNNN.vtp`) and UnstructuredGrid (`fem_NNNN.vtu`).
//!
//! This reads the subset the solvers write (sph-solver `output/vtk.rs`, fem-solver
//! `output.rs`): one `Piece`, `format="ascii"` data arrays, a `TimeValue` in
//! `FieldData`, `Points`, point and cell data arrays by name, and for unstructured
//! grids the `Cells` connectivity and offsets. Binary or appended arrays and several
//! pieces are reported as errors, not guessed at.

use std::path::{Path, PathBuf};

use crate::PlotError;

/// One data array: `components` values per point or cell, interleaved.
#[derive(Clone, Debug, PartialEq)]
pub struct DataArray {
    /// The array's `Name` attribute.
    pub name: String,
    /// Values per tuple (`NumberOfComponents`, 1 when absent).
    pub components: usize,
    /// The values, tuple by tuple, components interleaved.
    pub values: Vec<f64>,
}

impl DataArray {
    /// Number of tuples (points or cells).
    pub fn len(&self) -> usize {
        self.values.len() / self.components
    }

    /// Whether the array holds no tuple.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Component `k` of tuple `i`.
    pub fn get(&self, i: usize, k: usize) -> f64 {
        self.values[i * self.components + k]
    }
}

/// One frame of a series.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The frame's file.
    pub path: PathBuf,
    /// `FieldData` `TimeValue` (s), when the file has one.
    pub time: Option<f64>,
    /// Point coordinates (m).
    pub points: Vec<[f64; 3]>,
    /// Point data arrays read (those asked for), in file order.
    pub point_data: Vec<DataArray>,
    /// Cell data arrays read (those asked for), in file order.
    pub cell_data: Vec<DataArray>,
    /// Unstructured grid cells: point indices of all cells, one after the other...
    pub connectivity: Vec<usize>,
    /// ...and the end of each cell's run in `connectivity` (VTK's offsets).
    pub offsets: Vec<usize>,
}

impl Frame {
    /// The point data array named `name`.
    pub fn point_array(&self, name: &str) -> Option<&DataArray> {
        self.point_data.iter().find(|a| a.name == name)
    }

    /// The cell data array named `name`.
    pub fn cell_array(&self, name: &str) -> Option<&DataArray> {
        self.cell_data.iter().find(|a| a.name == name)
    }

    /// Point indices of every cell. Panics when `offsets` do not run up to the end of
    /// `connectivity`, which a frame from [`read_frame`] never has.
    pub fn cells(&self) -> impl Iterator<Item = &[usize]> {
        let starts = std::iter::once(0).chain(self.offsets.iter().copied());
        starts
            .zip(&self.offsets)
            .map(|(a, &b)| &self.connectivity[a..b])
    }
}

/// One data set of a `.pvd` collection.
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// Time (s).
    pub time: f64,
    /// The frame's file: the `file` attribute relative to the collection's folder.
    pub file: PathBuf,
}

/// Reads the `.pvd` collection `path`: its data sets in file order.
pub fn read_pvd(path: &Path) -> Result<Vec<PvdEntry>, PlotError> {
    let text = std::fs::read_to_string(path).map_err(|e| PlotError::io(path, e))?;
    parse_pvd(path, &text)
}

fn parse_pvd(path: &Path, text: &str) -> Result<Vec<PvdEntry>, PlotError> {
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut entries = Vec::new();
    for tag in Tags::new(text) {
        let tag = tag.map_err(|m| PlotError::parse(path, m))?;
        if tag.name() != "DataSet" {
            continue;
        }
        let time = attr(tag.text, "timestep")
            .ok_or_else(|| PlotError::parse(path, "a DataSet without timestep"))?;
        let time = time
            .trim()
            .parse::<f64>()
            .map_err(|_| PlotError::parse(path, format!("timestep {time:?} is not a number")))?;
        let file = attr(tag.text, "file")
            .filter(|f| !f.is_empty())
            .ok_or_else(|| PlotError::parse(path, "a DataSet without file"))?;
        entries.push(PvdEntry {
            time,
            file: dir.join(file),
        });
    }
    Ok(entries)
}

/// Reads the frame `path` (`.vtp` or `.vtu`): points, cells, the time and the point and
/// cell data arrays named in `arrays` (`None`: all of them). Parsing only the arrays
/// needed saves most of the time on big frames.
pub fn read_frame(path: &Path, arrays: Option<&[&str]>) -> Result<Frame, PlotError> {
    let text = std::fs::read_to_string(path).map_err(|e| PlotError::io(path, e))?;
    parse_frame(path, &text, arrays)
}

/// The sections of a piece whose arrays mean something different.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Section {
    FieldData,
    Points,
    PointData,
    CellData,
    Cells,
    /// Verts, Lines, Strips, Polys: PolyData topology, not read.
    Other,
}

fn section(name: &str) -> Option<Section> {
    Some(match name {
        "FieldData" => Section::FieldData,
        "Points" => Section::Points,
        "PointData" => Section::PointData,
        "CellData" => Section::CellData,
        "Cells" => Section::Cells,
        "Verts" | "Lines" | "Strips" | "Polys" => Section::Other,
        _ => return None,
    })
}

fn parse_frame(path: &Path, text: &str, wanted: Option<&[&str]>) -> Result<Frame, PlotError> {
    let bad = |m: String| PlotError::parse(path, m);
    let mut frame = Frame {
        path: path.to_owned(),
        time: None,
        points: Vec::new(),
        point_data: Vec::new(),
        cell_data: Vec::new(),
        connectivity: Vec::new(),
        offsets: Vec::new(),
    };
    let mut current: Option<(Section, &str)> = None;
    let mut pieces = 0;
    let (mut n_points, mut n_cells) = (None, None);
    let mut tags = Tags::new(text);
    while let Some(tag) = tags.next() {
        let tag = tag.map_err(bad)?;
        let name = tag.name();
        if tag.closing {
            if current.is_some_and(|(_, open)| open == name) {
                current = None;
            }
            continue;
        }
        if name == "Piece" {
            pieces += 1;
            if pieces > 1 {
                return Err(bad(
                    "several pieces: only single-piece files are read".into()
                ));
            }
            let count = |key: &str| -> Result<Option<usize>, PlotError> {
                attr(tag.text, key)
                    .map(|v| {
                        v.parse::<usize>()
                            .map_err(|_| bad(format!("{key}={v:?} is not a count")))
                    })
                    .transpose()
            };
            n_points = count("NumberOfPoints")?;
            n_cells = count("NumberOfCells")?;
            continue;
        }
        if let Some(s) = section(name) {
            if !tag.self_closing {
                current = Some((s, name));
            }
            continue;
        }
        if name != "DataArray" || tag.self_closing {
            continue;
        }
        let body = tags.body("</DataArray>").map_err(bad)?;
        let Some((s, _)) = current else { continue };
        let array = attr(tag.text, "Name").unwrap_or_default();
        let read = match s {
            Section::Points => true,
            Section::Cells => array == "connectivity" || array == "offsets",
            Section::FieldData => array == "TimeValue",
            Section::PointData | Section::CellData => {
                wanted.is_none_or(|names| names.contains(&array))
            }
            Section::Other => false,
        };
        if !read {
            continue;
        }
        let format = attr(tag.text, "format").unwrap_or("ascii");
        if format != "ascii" {
            return Err(bad(format!(
                "array {array:?} is format=\"{format}\": only ascii arrays are read"
            )));
        }
        let components = match attr(tag.text, "NumberOfComponents") {
            None => 1,
            Some(c) => match c.parse::<usize>() {
                Ok(c) if c > 0 => c,
                _ => return Err(bad(format!("array {array:?}: NumberOfComponents={c:?}"))),
            },
        };
        match s {
            Section::Cells => {
                let values = integers(body).map_err(|m| bad(format!("array {array:?}: {m}")))?;
                if array == "connectivity" {
                    frame.connectivity = values;
                } else {
                    frame.offsets = values;
                }
            }
            _ => {
                let values = numbers(body).map_err(|m| bad(format!("array {array:?}: {m}")))?;
                if values.len() % components != 0 {
                    return Err(bad(format!(
                        "array {array:?}: {} values are not a multiple of {components} components",
                        values.len()
                    )));
                }
                match s {
                    Section::FieldData => frame.time = values.first().copied(),
                    Section::Points => {
                        if components != 3 {
                            return Err(bad(format!("points have {components} components, not 3")));
                        }
                        frame.points = values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                    }
                    _ => {
                        let list = if s == Section::PointData {
                            &mut frame.point_data
                        } else {
                            &mut frame.cell_data
                        };
                        list.push(DataArray {
                            name: array.to_owned(),
                            components,
                            values,
                        });
                    }
                }
            }
        }
    }
    check_frame(&frame, n_points, n_cells).map_err(bad)?;
    Ok(frame)
}

/// Checks that arrays, points and cells agree with each other and with the counts.
fn check_frame(f: &Frame, n_points: Option<usize>, n_cells: Option<usize>) -> Result<(), String> {
    if let Some(n) = n_points
        && f.points.len() != n
    {
        return Err(format!("{} points for NumberOfPoints={n}", f.points.len()));
    }
    let n = f.points.len();
    if let Some(a) = f.point_data.iter().find(|a| a.len() != n) {
        return Err(format!(
            "point array {:?} has {} tuples for {n} points",
            a.name,
            a.len()
        ));
    }
    if f.connectivity.is_empty() != f.offsets.is_empty() && n_cells.unwrap_or(0) > 0 {
        return Err("cells need both connectivity and offsets".into());
    }
    let cells = f.offsets.len();
    if let Some(nc) = n_cells
        && cells != nc
    {
        return Err(format!("{cells} cell offsets for NumberOfCells={nc}"));
    }
    if f.offsets.windows(2).any(|w| w[1] < w[0])
        || f.offsets.last().is_some_and(|&e| e != f.connectivity.len())
    {
        return Err("cell offsets do not run up to the end of the connectivity".into());
    }
    if let Some(&i) = f.connectivity.iter().find(|&&i| i >= n) {
        return Err(format!("a cell refers to point {i} of {n}"));
    }
    if let Some(a) = f.cell_data.iter().find(|a| a.len() != cells) {
        return Err(format!(
            "cell array {:?} has {} tuples for {cells} cells",
            a.name,
            a.len()
        ));
    }
    Ok(())
}

fn numbers(body: &str) -> Result<Vec<f64>, String> {
    body.split_ascii_whitespace()
        .map(|v| {
            v.parse::<f64>()
                .map_err(|_| format!("{v:?} is not a number"))
        })
        .collect()
}

fn integers(body: &str) -> Result<Vec<usize>, String> {
    body.split_ascii_whitespace()
        .map(|v| {
            v.parse::<usize>()
                .map_err(|_| format!("{v:?} is not a non-negative integer"))
        })
        .collect()
}

/// The value of attribute `key` in the tag text `tag`.
fn attr<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
    let pattern = format!("{key}=\"");
    let mut from = 0;
    while let Some(i) = tag[from..].find(&pattern) {
        let at = from + i;
        from = at + pattern.len();
        if at > 0 && tag.as_bytes()[at - 1].is_ascii_whitespace() {
            let value = &tag[from..];
            return value.find('"').map(|end| &value[..end]);
        }
    }
    None
}

/// An XML tag: the text between `<` and `>`.
struct Tag<'a> {
    text: &'a str,
    closing: bool,
    self_closing: bool,
}

impl<'a> Tag<'a> {
    fn name(&self) -> &'a str {
        self.text
            .trim_start_matches('/')
            .split(|c: char| c.is_ascii_whitespace() || c == '/')
            .next()
            .unwrap_or("")
    }
}

/// The tags of an XML text in order, skipping declarations and comments.
struct Tags<'a> {
    text: &'a str,
    pos: usize,
}

impl<'a> Tags<'a> {
    fn new(text: &'a str) -> Self {
        Self { text, pos: 0 }
    }

    /// The text from here to `end` (skipped over).
    fn body(&mut self, end: &str) -> Result<&'a str, String> {
        let rest = &self.text[self.pos..];
        let i = rest
            .find(end)
            .ok_or_else(|| format!("no {end} after a DataArray"))?;
        self.pos += i + end.len();
        Ok(&rest[..i])
    }
}

impl<'a> Iterator for Tags<'a> {
    type Item = Result<Tag<'a>, String>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let start = self.pos + self.text[self.pos..].find('<')?;
            let Some(len) = self.text[start..].find('>') else {
                self.pos = self.text.len();
                return Some(Err("unterminated tag (file cut short?)".into()));
            };
            let text = &self.text[start + 1..start + len];
            self.pos = start + len + 1;
            if text.starts_with('?') || text.starts_with('!') {
                continue;
            }
            return Some(Ok(Tag {
                text,
                closing: text.starts_with('/'),
                self_closing: text.ends_with('/'),
            }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A particle frame in the layout of sph-solver's `write_vtp`.
    const VTP: &str = r#"<?xml version="1.0"?>
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <PolyData>
    <FieldData>
      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">2e-5</DataArray>
    </FieldData>
    <Piece NumberOfPoints="3" NumberOfVerts="3" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">
      <PointData Scalars="pressure" Vectors="velocity">
        <DataArray type="UInt16" Name="part_id" format="ascii">
0 1 1
        </DataArray>
        <DataArray type="Float64" Name="velocity" NumberOfComponents="3" format="ascii">
1.000000e0 2.000000e0 5.941000e3
0e0 0e0 1.5e3
0 0 -2.5e2
        </DataArray>
        <DataArray type="Float64" Name="pressure" format="ascii">
1e9 2e9 0
        </DataArray>
        <DataArray type="Float64" Name="mass" format="ascii">
1e-6 2e-6 3e-6
        </DataArray>
      </PointData>
      <Points>
        <DataArray type="Float64" NumberOfComponents="3" format="ascii">
0.000000000e0 0.000000000e0 -1.000000000e-3
1.000000000e-3 0e0 2.5e-3
2e-3 1e-3 3e-3
        </DataArray>
      </Points>
      <Verts>
        <DataArray type="Int64" Name="connectivity" format="ascii">
0 1 2
        </DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">
1 2 3
        </DataArray>
      </Verts>
    </Piece>
  </PolyData>
</VTKFile>
"#;

    /// An FE frame in the layout of fem-solver's `vtu`: one hexahedron.
    const VTU: &str = r#"<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">
<UnstructuredGrid>
<Piece NumberOfPoints="8" NumberOfCells="1">
<Points>
<DataArray type="Float64" NumberOfComponents="3" format="ascii">
0e0 0e0 2e-2
1e-3 0e0 2e-2
1e-3 1e-3 2e-2
0e0 1e-3 2e-2
0e0 0e0 2.1e-2
1e-3 0e0 2.1e-2
1e-3 1e-3 2.1e-2
0e0 1e-3 2.1e-2
</DataArray>
</Points>
<Cells>
<DataArray type="Int64" Name="connectivity" format="ascii">
0 1 2 3 4 5 6 7
</DataArray>
<DataArray type="Int64" Name="offsets" format="ascii">
8
</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">
12
</DataArray>
</Cells>
<PointData Vectors="velocity">
<DataArray type="Float64" Name="velocity" NumberOfComponents="3" format="ascii">
0 0 1
0 0 1
0 0 1
0 0 1
0 0 2
0 0 2
0 0 2
0 0 2
</DataArray>
</PointData>
<CellData Scalars="von_mises">
<DataArray type="Float64" Name="von_mises" format="ascii">
1.25e8
</DataArray>
<DataArray type="Float64" Name="pressure" format="ascii">
-3e7
</DataArray>
<DataArray type="UInt8" Name="eroded" format="ascii">
0
</DataArray>
<DataArray type="Int32" Name="part" format="ascii">
0
</DataArray>
</CellData>
</Piece>
</UnstructuredGrid>
</VTKFile>
"#;

    #[test]
    fn particle_frame_round_trips() {
        let f = parse_frame(Path::new("particles_0010.vtp"), VTP, None).unwrap();
        assert_eq!(f.time, Some(2e-5));
        assert_eq!(f.points.len(), 3);
        assert_eq!(f.points[1], [1e-3, 0.0, 2.5e-3]);
        let v = f.point_array("velocity").unwrap();
        assert_eq!((v.components, v.len()), (3, 3));
        assert_eq!(v.get(0, 2), 5941.0);
        assert_eq!(f.point_array("part_id").unwrap().values, [0.0, 1.0, 1.0]);
        assert_eq!(f.point_array("mass").unwrap().get(2, 0), 3e-6);
        assert!(f.offsets.is_empty(), "PolyData verts are not read as cells");
        let only = parse_frame(Path::new("p.vtp"), VTP, Some(&["mass"])).unwrap();
        assert_eq!(only.point_data.len(), 1);
        assert!(only.point_array("velocity").is_none());
    }

    #[test]
    fn fe_frame_round_trips() {
        let f = parse_frame(
            Path::new("fem_0001.vtu"),
            VTU,
            Some(&["von_mises", "eroded"]),
        )
        .unwrap();
        assert_eq!(f.time, None);
        assert_eq!(f.points.len(), 8);
        let cells: Vec<&[usize]> = f.cells().collect();
        assert_eq!(cells, [&[0, 1, 2, 3, 4, 5, 6, 7][..]]);
        assert_eq!(f.cell_array("von_mises").unwrap().values, [1.25e8]);
        assert_eq!(f.cell_array("eroded").unwrap().values, [0.0]);
        assert!(f.cell_array("pressure").is_none());
        assert!(f.point_array("velocity").is_none());
    }

    #[test]
    fn collections_of_both_solvers_parse() {
        let sph = r#"<?xml version="1.0"?>
<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">
  <Collection>
    <DataSet timestep="0e0" group="" part="0" file="particles_0000.vtp"/>
    <DataSet timestep="9.999999999999999e-6" group="" part="0" file="particles_0001.vtp"/>
  </Collection>
</VTKFile>
"#;
        let e = parse_pvd(Path::new("run/sph/particles.pvd"), sph).unwrap();
        assert_eq!(e.len(), 2);
        assert_eq!(e[1].time, 9.999999999999999e-6);
        assert_eq!(e[1].file, Path::new("run/sph/particles_0001.vtp"));
        let fem = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n<DataSet timestep=\"1.503112033e-6\" part=\"0\" file=\"fem_0001.vtu\"/>\n</Collection>\n</VTKFile>\n";
        let e = parse_pvd(Path::new("fem.pvd"), fem).unwrap();
        assert_eq!(e[0].file, Path::new("fem_0001.vtu"));
        assert!(parse_pvd(Path::new("x.pvd"), "").unwrap().is_empty());
        let bad = parse_pvd(
            Path::new("bad.pvd"),
            "<DataSet timestep=\"soon\" file=\"a.vtp\"/>",
        );
        assert!(bad.unwrap_err().to_string().contains("bad.pvd"));
    }

    #[test]
    fn malformed_frames_are_errors_naming_the_file() {
        let cases = [
            VTP.replace("0 1 1\n", "0 1\n"),
            VTP.replace("NumberOfPoints=\"3\"", "NumberOfPoints=\"4\""),
            VTP.replace("1e9 2e9 0", "1e9 oops 0"),
            VTP.replace("format=\"ascii\">\n1e-6", "format=\"binary\">\n1e-6"),
            VTP[..VTP.len() / 2].to_owned(),
            VTU.replace("0 1 2 3 4 5 6 7", "0 1 2 3 4 5 6 9"),
            VTU.replace("\n8\n", "\n7\n"),
            VTU.replace(
                "<Piece NumberOfPoints=\"8\" NumberOfCells=\"1\">",
                "<Piece NumberOfPoints=\"8\" NumberOfCells=\"2\">",
            ),
        ];
        for (k, text) in cases.iter().enumerate() {
            let e = parse_frame(Path::new("frame_bad.vtx"), text, None);
            let e = e.err().unwrap_or_else(|| panic!("case {k} parsed"));
            assert!(e.to_string().contains("frame_bad.vtx"), "{e}");
        }
        let empty = VTP
            .replace("NumberOfPoints=\"3\"", "NumberOfPoints=\"0\"")
            .replace("0 1 1\n", "")
            .replace("1e9 2e9 0", "")
            .replace("1e-6 2e-6 3e-6", "");
        let f = parse_frame(Path::new("e.vtp"), &empty, Some(&["part_id", "mass"]));
        assert!(f.is_err(), "points still listed: {f:?}");
        let none = "<VTKFile><PolyData><Piece NumberOfPoints=\"0\"><Points><DataArray NumberOfComponents=\"3\" format=\"ascii\"></DataArray></Points></Piece></PolyData></VTKFile>";
        assert!(
            parse_frame(Path::new("n.vtp"), none, None)
                .unwrap()
                .points
                .is_empty()
        );
    }

    #[test]
    fn attributes_match_whole_names() {
        assert_eq!(
            attr(r#"DataArray TypeName="a" Name="b""#, "Name"),
            Some("b")
        );
        assert_eq!(attr(r#"DataArray Name="b"#, "Name"), None);
        assert_eq!(attr("DataArray", "Name"), None);
    }
}
