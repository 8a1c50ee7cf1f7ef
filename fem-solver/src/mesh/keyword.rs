//! LS-DYNA keyword reader (and writer) for solid meshes.
//!
//! Read: `*NODE`, `*ELEMENT_SOLID` (one-line and two-line forms), `*PART`,
//! `*SECTION_SOLID`, `*SET_NODE_LIST`, `*SET_SEGMENT` (each with or without `_TITLE`),
//! `*BOUNDARY_SPC_SET`, `*BOUNDARY_SPC_NODE`; `*KEYWORD`, `*TITLE` and `*END` are
//! understood; any other keyword is skipped with one warning per keyword name. Cards are
//! fixed width (LS-DYNA Keyword User's Manual Vol. I: `*NODE` 8+16+16+16+8+8, element
//! cards 8 per field, the rest 10 per field) unless the line holds a comma, in which
//! case it is free format. `$` starts a comment line. Units are whatever the file
//! uses; the case expects SI (m).
//!
//! Errors name the file and the line: a non-numeric field, an element or set that
//! refers to a node that does not exist, an element whose part has no `*PART`, a part
//! whose section has no `*SECTION_SOLID`, an inverted or degenerate element.
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::Path;

use super::{DofMask, Mesh};
use crate::error::MeshError;

/// One data line: 1-based line number and text.
type Line<'a> = (usize, &'a str);

/// Sets of file ids: set id, name (the title, else the set id), and the ids, each with
/// the line it was read from.
type IdList<T> = Vec<(u64, String, Vec<(T, usize)>)>;

struct Block<'a> {
    name: String,
    line: usize,
    data: Vec<Line<'a>>,
}

struct Reader<'a> {
    file: &'a Path,
}

impl Reader<'_> {
    fn error(&self, line: usize, message: String) -> MeshError {
        MeshError {
            file: self.file.to_path_buf(),
            line: Some(line),
            message,
        }
    }

    /// Fields of a card: comma-separated, or fixed `widths` (the last width repeats).
    fn fields<'t>(&self, text: &'t str, widths: &[usize], count: usize) -> Vec<&'t str> {
        if text.contains(',') {
            return text.split(',').map(str::trim).collect();
        }
        let mut out = Vec::with_capacity(count);
        let mut pos = 0;
        for k in 0..count {
            let w = widths[k.min(widths.len() - 1)];
            if pos >= text.len() {
                break;
            }
            // A field ends on a character, not inside one: a non-ASCII character that
            // straddles a column then shows in the field (and fails to parse) instead of
            // emptying it.
            let mut end = (pos + w).min(text.len());
            while !text.is_char_boundary(end) {
                end += 1;
            }
            out.push(text[pos..end].trim());
            pos = end;
        }
        out
    }

    fn int(
        &self,
        line: usize,
        keyword: &str,
        what: &str,
        field: Option<&&str>,
    ) -> Result<u64, MeshError> {
        let f = field.copied().unwrap_or("");
        if f.is_empty() {
            return Ok(0);
        }
        f.parse::<u64>().or_else(|_| {
            // Integers written as reals (e.g. "1.") are accepted when exact.
            f.parse::<f64>()
                .ok()
                .filter(|v| v.fract() == 0.0 && *v >= 0.0 && *v < u64::MAX as f64)
                .map(|v| v as u64)
                .ok_or_else(|| {
                    self.error(
                        line,
                        format!("{keyword}: field `{what}` is not an integer: `{f}`"),
                    )
                })
        })
    }

    fn real(
        &self,
        line: usize,
        keyword: &str,
        what: &str,
        field: Option<&&str>,
    ) -> Result<f64, MeshError> {
        let f = field.copied().unwrap_or("");
        if f.is_empty() {
            return Ok(0.0);
        }
        // Fortran-style exponents without `e` (1.5-3) are not accepted: LS-DYNA writes `e`.
        f.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                self.error(
                    line,
                    format!("{keyword}: field `{what}` is not a number: `{f}`"),
                )
            })
    }
}

/// Parses a keyword file's text; `file` names it in errors. Returns the mesh (all
/// elements in part 0) and the warnings.
pub fn parse(text: &str, file: &Path) -> Result<(Mesh, Vec<String>), MeshError> {
    let r = Reader { file };
    let mut blocks: Vec<Block<'_>> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let t = raw.trim_end();
        if t.starts_with('$') {
            continue;
        }
        if let Some(k) = t.strip_prefix('*') {
            let name = k
                .split_whitespace()
                .next()
                .unwrap_or("")
                .to_ascii_uppercase();
            blocks.push(Block {
                name,
                line,
                data: Vec::new(),
            });
        } else if let Some(b) = blocks.last_mut() {
            if !t.trim().is_empty() {
                b.data.push((line, t));
            }
        } else if !t.trim().is_empty() {
            return Err(r.error(line, "data before the first keyword".into()));
        }
    }

    let mut mesh = Mesh::default();
    let mut warnings = Vec::new();
    let mut skipped: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let mut node_index: HashMap<u64, u32> = HashMap::new();
    // (element id, part id, connectivity by node id, line)
    let mut raw_elements: Vec<(u64, u64, [u64; 8], usize)> = Vec::new();
    let mut parts: HashMap<u64, (u64, usize)> = HashMap::new(); // pid → (secid, line)
    let mut sections: HashMap<u64, usize> = HashMap::new();
    let mut node_sets: IdList<u64> = Vec::new();
    let mut seg_sets: IdList<[u64; 4]> = Vec::new();
    let mut spc: Vec<(Option<u64>, u64, DofMask, usize)> = Vec::new(); // (set, node, mask, line)

    for b in &blocks {
        let kw = format!("*{}", b.name);
        let (base, titled) = match b.name.strip_suffix("_TITLE") {
            Some(s) => (s, true),
            None => (b.name.as_str(), false),
        };
        let mut data = b.data.iter().copied();
        let title = if titled && base != "PART" {
            data.next().map(|(_, t)| t.trim().to_owned())
        } else {
            None
        };
        match base {
            "KEYWORD" | "END" => {}
            "TITLE" => {}
            "NODE" => {
                for (line, t) in data {
                    let f = r.fields(t, &[8, 16, 16, 16, 8, 8], 6);
                    let id = r.int(line, &kw, "nid", f.first())?;
                    if id == 0 {
                        return Err(r.error(line, format!("{kw}: node id must be > 0")));
                    }
                    let p = [
                        r.real(line, &kw, "x", f.get(1))?,
                        r.real(line, &kw, "y", f.get(2))?,
                        r.real(line, &kw, "z", f.get(3))?,
                    ];
                    if node_index.insert(id, mesh.positions.len() as u32).is_some() {
                        return Err(r.error(line, format!("{kw}: node {id} defined twice")));
                    }
                    mesh.positions.push(p);
                    mesh.node_ids.push(id);
                    let tc = r.int(line, &kw, "tc", f.get(4))?;
                    let mask: DofMask = match tc {
                        0 => 0,
                        1 => 1,
                        2 => 2,
                        3 => 4,
                        4 => 3,
                        5 => 6,
                        6 => 5,
                        _ => 7,
                    };
                    if mask != 0 {
                        spc.push((None, id, mask, line));
                    }
                }
            }
            "ELEMENT_SOLID" => {
                let mut data = data.peekable();
                while let Some((line, t)) = data.next() {
                    let f = r.fields(t, &[8], 10);
                    let eid = r.int(line, &kw, "eid", f.first())?;
                    let pid = r.int(line, &kw, "pid", f.get(1))?;
                    let nodes_on_line = f.iter().skip(2).any(|s| !s.is_empty());
                    let nf: Vec<&str> = if nodes_on_line {
                        f[2..].to_vec()
                    } else {
                        let (l2, t2) = data.next().ok_or_else(|| {
                            r.error(line, format!("{kw}: element {eid} has no node card"))
                        })?;
                        let g = r.fields(t2, &[8], 10);
                        let _ = l2;
                        g
                    };
                    let mut conn = [0u64; 8];
                    for (k, c) in conn.iter_mut().enumerate() {
                        *c = r.int(line, &kw, &format!("n{}", k + 1), nf.get(k))?;
                        if *c == 0 {
                            return Err(r.error(
                                line,
                                format!("{kw}: element {eid} lacks node n{}", k + 1),
                            ));
                        }
                    }
                    raw_elements.push((eid, pid, conn, line));
                }
            }
            "PART" => {
                let cards: Vec<Line<'_>> = data.collect();
                for pair in cards.chunks(2) {
                    let &[_, (line, t)] = pair else {
                        return Err(
                            r.error(pair[0].0, format!("{kw}: heading without its part card"))
                        );
                    };
                    let f = r.fields(t, &[10], 8);
                    let pid = r.int(line, &kw, "pid", f.first())?;
                    let secid = r.int(line, &kw, "secid", f.get(1))?;
                    parts.insert(pid, (secid, line));
                }
            }
            "SECTION_SOLID" => {
                for (line, t) in data {
                    let f = r.fields(t, &[10], 3);
                    let secid = r.int(line, &kw, "secid", f.first())?;
                    sections.insert(secid, line);
                }
            }
            "SET_NODE_LIST" => {
                let Some((line, t)) = data.next() else {
                    return Err(r.error(b.line, format!("{kw}: missing the set card")));
                };
                let f = r.fields(t, &[10], 6);
                let sid = r.int(line, &kw, "sid", f.first())?;
                let mut nodes = Vec::new();
                for (line, t) in data {
                    for (k, s) in r.fields(t, &[10], 8).iter().enumerate() {
                        let n = r.int(line, &kw, &format!("nid{}", k + 1), Some(s))?;
                        if n != 0 {
                            nodes.push((n, line));
                        }
                    }
                }
                node_sets.push((
                    sid,
                    title
                        .filter(|t| !t.is_empty())
                        .unwrap_or_else(|| sid.to_string()),
                    nodes,
                ));
            }
            "SET_SEGMENT" => {
                let Some((line, t)) = data.next() else {
                    return Err(r.error(b.line, format!("{kw}: missing the set card")));
                };
                let f = r.fields(t, &[10], 5);
                let sid = r.int(line, &kw, "sid", f.first())?;
                let mut segs = Vec::new();
                for (line, t) in data {
                    let f = r.fields(t, &[10], 8);
                    let mut s = [0u64; 4];
                    for (k, v) in s.iter_mut().enumerate() {
                        *v = r.int(line, &kw, &format!("n{}", k + 1), f.get(k))?;
                    }
                    segs.push((s, line));
                }
                seg_sets.push((
                    sid,
                    title
                        .filter(|t| !t.is_empty())
                        .unwrap_or_else(|| sid.to_string()),
                    segs,
                ));
            }
            "BOUNDARY_SPC_SET" | "BOUNDARY_SPC_NODE" => {
                for (line, t) in data {
                    let f = r.fields(t, &[10], 8);
                    let id = r.int(
                        line,
                        &kw,
                        if base == "BOUNDARY_SPC_SET" {
                            "sid"
                        } else {
                            "nid"
                        },
                        f.first(),
                    )?;
                    let mut mask: DofMask = 0;
                    for (k, what) in ["dofx", "dofy", "dofz"].iter().enumerate() {
                        if r.int(line, &kw, what, f.get(2 + k))? != 0 {
                            mask |= 1 << k;
                        }
                    }
                    if base == "BOUNDARY_SPC_SET" {
                        spc.push((Some(id), 0, mask, line));
                    } else {
                        spc.push((None, id, mask, line));
                    }
                }
            }
            _ => {
                let e = skipped.entry(b.name.clone()).or_insert((b.line, 0));
                e.1 += 1;
            }
        }
    }
    if !skipped.is_empty() {
        warnings.push(skipped_summary(file, &skipped));
    }

    if raw_elements.is_empty() {
        return Err(MeshError {
            file: file.to_path_buf(),
            line: None,
            message: "no *ELEMENT_SOLID elements".into(),
        });
    }
    let node = |id: u64, line: usize, what: &str| {
        node_index.get(&id).copied().ok_or_else(|| {
            r.error(
                line,
                format!("{what} refers to node {id}, which no *NODE defines"),
            )
        })
    };
    let mut seen_parts: BTreeMap<u64, ()> = BTreeMap::new();
    let mut element_lines = Vec::with_capacity(raw_elements.len());
    let mut element_first_line: HashMap<u64, usize> = HashMap::new();
    for (eid, pid, conn, line) in &raw_elements {
        if let Some(first) = element_first_line.insert(*eid, *line) {
            return Err(r.error(
                *line,
                format!("*ELEMENT_SOLID element {eid} defined twice (first on line {first})"),
            ));
        }
        let mut c = [0u32; 8];
        for (ci, &id) in c.iter_mut().zip(conn) {
            *ci = node(id, *line, &format!("*ELEMENT_SOLID element {eid}"))?;
        }
        if !parts.contains_key(pid) {
            return Err(r.error(
                *line,
                format!(
                    "*ELEMENT_SOLID element {eid} refers to part {pid}, which no *PART defines"
                ),
            ));
        }
        seen_parts.insert(*pid, ());
        mesh.elements.push(c);
        mesh.element_ids.push(*eid);
        mesh.element_part.push(0);
        element_lines.push(*line);
    }
    for pid in seen_parts.keys() {
        let (secid, line) = parts[pid];
        if !sections.contains_key(&secid) {
            return Err(r.error(
                line,
                format!("*PART {pid} refers to section {secid}, which no *SECTION_SOLID defines"),
            ));
        }
    }
    // *BOUNDARY_SPC_SET names its set by id, also when the set has a title.
    let mut sid_nodes: HashMap<u64, Vec<u32>> = HashMap::new();
    for (sid, name, nodes) in node_sets {
        let mut v = Vec::with_capacity(nodes.len());
        for (id, line) in nodes {
            v.push(node(id, line, &format!("*SET_NODE_LIST {name}"))?);
        }
        v.sort_unstable();
        v.dedup();
        sid_nodes.insert(sid, v.clone());
        mesh.node_sets.insert(name, v);
    }
    for (_, name, segs) in seg_sets {
        let mut v = Vec::with_capacity(segs.len());
        for (s, line) in segs {
            let mut q = [0u32; 4];
            for (qi, &id) in q.iter_mut().zip(&s) {
                *qi = node(id, line, &format!("*SET_SEGMENT {name}"))?;
            }
            v.push(q);
        }
        mesh.segment_sets.insert(name, v);
    }
    for (set, id, mask, line) in spc {
        match set {
            Some(sid) => {
                let nodes = sid_nodes
                    .get(&sid)
                    .ok_or_else(|| r.error(line, format!("*BOUNDARY_SPC_SET refers to node set {sid}, which no *SET_NODE_LIST defines")))?;
                mesh.spc.extend(nodes.iter().map(|&n| (n, mask)));
            }
            None => mesh
                .spc
                .push((node(id, line, "*BOUNDARY_SPC_NODE / *NODE tc")?, mask)),
        }
    }
    if let Some(bad) = mesh.find_bad_element() {
        return Err(r.error(
            element_lines[bad.index],
            format!(
                "*ELEMENT_SOLID element {} is inverted or degenerate (corner Jacobian ratio {:.3})",
                mesh.element_ids[bad.index], bad.quality
            ),
        ));
    }
    Ok((mesh, warnings))
}

/// Writes `mesh` as a keyword file (free format, shortest round-trip numbers, so a
/// re-read gives bit-identical coordinates): `*NODE`, one `*PART` (pid 1, section 1),
/// `*SECTION_SOLID`, `*ELEMENT_SOLID`, a `*SET_NODE_LIST_TITLE` and
/// `*SET_SEGMENT_TITLE` per set.
pub fn write(mesh: &Mesh, title: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "*KEYWORD\n*TITLE\n{title}\n*NODE");
    for (id, p) in mesh.node_ids.iter().zip(&mesh.positions) {
        let _ = writeln!(s, "{id}, {:?}, {:?}, {:?}", p[0], p[1], p[2]);
    }
    let _ = writeln!(
        s,
        "*SECTION_SOLID\n$   secid    elform\n         1         1"
    );
    let _ = writeln!(
        s,
        "*PART\n{title}\n$     pid     secid       mid\n         1         1         1"
    );
    let _ = writeln!(s, "*ELEMENT_SOLID");
    for (id, c) in mesh.element_ids.iter().zip(&mesh.elements) {
        let n = c.map(|k| mesh.node_ids[k as usize]);
        let _ = writeln!(
            s,
            "{id:>8}{:>8}{}",
            1,
            n.iter().map(|v| format!("{v:>8}")).collect::<String>()
        );
    }
    for (k, (name, nodes)) in mesh.node_sets.iter().enumerate() {
        let _ = writeln!(s, "*SET_NODE_LIST_TITLE\n{name}\n{:>10}", k + 1);
        for chunk in nodes.chunks(8) {
            let _ = writeln!(
                s,
                "{}",
                chunk
                    .iter()
                    .map(|&n| format!("{:>10}", mesh.node_ids[n as usize]))
                    .collect::<String>()
            );
        }
    }
    for (k, (name, segs)) in mesh.segment_sets.iter().enumerate() {
        let _ = writeln!(s, "*SET_SEGMENT_TITLE\n{name}\n{:>10}", k + 1);
        for q in segs {
            let _ = writeln!(
                s,
                "{}",
                q.iter()
                    .map(|&n| format!("{:>10}", mesh.node_ids[n as usize]))
                    .collect::<String>()
            );
        }
    }
    s.push_str("*END\n");
    s
}

/// One line for every keyword a deck's reader skipped: each name with its first line
/// and count, and what applies instead. A material or equation-of-state card is not
/// read: the case's TOML material of the part applies.
fn skipped_summary(file: &Path, skipped: &BTreeMap<String, (usize, usize)>) -> String {
    let names: Vec<String> = skipped
        .iter()
        .map(|(name, (line, count))| {
            if *count > 1 {
                format!("*{name} (line {line}, {count} times)")
            } else {
                format!("*{name} (line {line})")
            }
        })
        .collect();
    let materials = skipped
        .keys()
        .any(|n| n.starts_with("MAT") || n.starts_with("EOS"));
    format!(
        "{}: skipped {} unsupported keyword{}: {}{}",
        file.display(),
        skipped.len(),
        if skipped.len() == 1 { "" } else { "s" },
        names.join(", "),
        if materials {
            "; the case's TOML material of each part applies instead of the deck's material cards"
        } else {
            ""
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE: &str = "\
*KEYWORD
$ a unit cube in fixed format
*NODE
       1             0.0             0.0             0.0
       2             1.0             0.0             0.0
       3             1.0             1.0             0.0
       4             0.0             1.0             0.0
       5             0.0             0.0             1.0
       6             1.0             0.0             1.0
       7             1.0             1.0             1.0
       8             0.0             1.0             1.0
*PART
cube
         1         1         1
*SECTION_SOLID
         1         1
*ELEMENT_SOLID
      10       1       1       2       3       4       5       6       7       8
*SET_NODE_LIST
         7
         1         2         3         4
*BOUNDARY_SPC_SET
         7         0         0         0         1
*CONTROL_TERMINATION
1.0
*DATABASE_BINARY_D3PLOT
1.0
*END
";

    fn parse_str(s: &str) -> Result<(Mesh, Vec<String>), MeshError> {
        parse(s, Path::new("cube.k"))
    }

    /// Issue 31: a deck with two elements of one id loaded, the second silently
    /// standing beside the first.
    #[test]
    fn an_element_id_defined_twice_is_refused_with_its_line() {
        let card =
            "      10       1       1       2       3       4       5       6       7       8\n";
        let text = CUBE.replace(card, &format!("{card}{card}"));
        let e = parse_str(&text).unwrap_err();
        let second = text.lines().position(|l| l == card.trim_end()).unwrap() + 2;
        assert_eq!(e.line, Some(second), "{e}");
        assert!(e.message.contains("element 10 defined twice"), "{e}");
    }

    #[test]
    fn reads_fixed_format_with_sets_and_spc() {
        let (m, w) = parse_str(CUBE).unwrap();
        assert_eq!(m.positions.len(), 8);
        assert_eq!(m.elements, vec![[0, 1, 2, 3, 4, 5, 6, 7]]);
        assert_eq!(m.element_ids, vec![10]);
        assert_eq!(m.node_sets["7"], vec![0, 1, 2, 3]);
        assert_eq!(m.spc, vec![(0, 4), (1, 4), (2, 4), (3, 4)]);
        // One summary line for every skipped keyword, each with its first line.
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].starts_with("cube.k: skipped 2 unsupported keywords: "),
            "{w:?}"
        );
        assert!(w[0].contains("*CONTROL_TERMINATION (line 24)"), "{w:?}");
        assert!(w[0].contains("*DATABASE_BINARY_D3PLOT (line 26)"), "{w:?}");
        assert!(
            !w[0].contains("TOML material"),
            "no material card skipped: {w:?}"
        );
    }

    #[test]
    fn reads_comma_format_and_two_line_elements() {
        let text = CUBE
            .replace("       1             0.0             0.0             0.0", "1, 0.0, 0.0, 0.0")
            .replace(
                "      10       1       1       2       3       4       5       6       7       8",
                "      10       1\n       1       2       3       4       5       6       7       8",
            );
        let (m, _) = parse_str(&text).unwrap();
        assert_eq!(m.positions[0], [0.0; 3]);
        assert_eq!(m.elements.len(), 1);
    }

    fn line_of(err: &MeshError) -> usize {
        err.line.expect("error has a line")
    }

    #[test]
    fn bad_node_reference_names_the_element_line() {
        let text = CUBE.replace("       7       8\n*SET", "       7      99\n*SET");
        let e = parse_str(&text).unwrap_err();
        assert_eq!(line_of(&e), 18, "{e}");
        assert!(
            e.to_string().starts_with("cube.k:18: ") && e.message.contains("node 99"),
            "{e}"
        );
    }

    #[test]
    fn missing_section_names_the_part_card() {
        let text = CUBE.replace("*SECTION_SOLID\n         1         1\n", "");
        let e = parse_str(&text).unwrap_err();
        assert_eq!(line_of(&e), 14, "{e}");
        assert!(e.message.contains("section 1"), "{e}");
    }

    #[test]
    fn non_numeric_field_names_its_line() {
        let text = CUBE.replace(
            "       3             1.0             1.0",
            "       3             1.0             abc",
        );
        let e = parse_str(&text).unwrap_err();
        assert_eq!(line_of(&e), 6, "{e}");
        assert!(
            e.message.contains("`y`") && e.message.contains("abc"),
            "{e}"
        );
    }

    #[test]
    fn inverted_element_is_reported_with_its_id_and_line() {
        let text = CUBE.replace(
            "      10       1       1       2       3       4       5       6       7       8",
            "      10       1       5       6       7       8       1       2       3       4",
        );
        let e = parse_str(&text).unwrap_err();
        assert_eq!(line_of(&e), 18, "{e}");
        assert!(
            e.message.contains("element 10") && e.message.contains("inverted"),
            "{e}"
        );
    }

    /// Found writing the fuzz seeds: the set of a `*BOUNDARY_SPC_SET` was looked up by
    /// title.
    #[test]
    fn spc_set_finds_a_titled_set_by_its_id() {
        let text = CUBE.replace("*SET_NODE_LIST\n", "*SET_NODE_LIST_TITLE\nbottom\n");
        let (m, _) = parse_str(&text).unwrap();
        assert_eq!(m.node_sets["bottom"], vec![0, 1, 2, 3]);
        assert_eq!(m.spc, vec![(0, 4), (1, 4), (2, 4), (3, 4)]);
    }

    /// A non-ASCII character across a column boundary used to empty both fields, which
    /// then read as 0.
    #[test]
    fn non_ascii_across_columns_is_an_error() {
        let text = CUBE.replace(
            "       3             1.0             1.0",
            "       3             1.0            1.0é",
        );
        let e = parse_str(&text).unwrap_err();
        assert_eq!(line_of(&e), 6, "{e}");
        assert!(e.message.contains("1.0é"), "{e}");
    }

    #[test]
    fn integer_beyond_u64_is_an_error() {
        let text = CUBE.replace("      10       1       1", "    1e30       1       1");
        let e = parse_str(&text).unwrap_err();
        assert_eq!(line_of(&e), 18, "{e}");
        assert!(e.message.contains("`eid`"), "{e}");
    }

    #[test]
    fn write_then_read_is_identity() {
        let m = crate::mesh::generate::block(
            [0.0; 3],
            [0.3, 0.2, 0.1],
            [3, 2, 1],
            [1.7, 1.0, 1.0],
            None,
        )
        .unwrap();
        let text = write(&m, "plate");
        let (r, w) = parse(&text, Path::new("plate.k")).unwrap();
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(r.positions, m.positions);
        assert_eq!(r.elements, m.elements);
        assert_eq!(r.node_sets, m.node_sets);
        assert_eq!(r.segment_sets, m.segment_sets);
    }
}
