//! Fuzzing of the mesh readers (LS-DYNA keyword, Gmsh 4 ASCII): mutated small valid
//! files in both card formats and random text. Oracle: no panic, an answer within the
//! harness's time limit; a mesh that is read is consistent (every index in range, every
//! coordinate finite); every error is one line naming the file and a line inside it,
//! except the two that are about the whole file. `fuzz/corpus/{keyword,gmsh}/` holds
//! the inputs that found bugs and a few others, re-checked by the corpus tests.
#[path = "../../fuzz/harness.rs"]
mod harness;

use std::fmt::Write as _;
use std::path::Path;

use hvi_fem_solver::mesh::{generate, gmsh, keyword};
use hvi_fem_solver::{Mesh, MeshError};

use harness::{Verdict, corpus, fuzz, text_inputs};

/// Inputs per target per run of `cargo test` (a few seconds each in release).
const DEFAULT_CASES: u64 = 3000;

/// Errors that are about the whole file, so have no line.
const WHOLE_FILE_ERRORS: &[&str] = &[
    "no *ELEMENT_SOLID elements",
    "no hexahedra (element type 5)",
];

const KEYWORD_TOKENS: &[&str] = &[
    "*KEYWORD",
    "*NODE",
    "*ELEMENT_SOLID",
    "*PART",
    "*SECTION_SOLID",
    "*SET_NODE_LIST",
    "*SET_NODE_LIST_TITLE",
    "*SET_SEGMENT",
    "*SET_SEGMENT_TITLE",
    "*BOUNDARY_SPC_SET",
    "*BOUNDARY_SPC_NODE",
    "*PART_TITLE",
    "*TITLE",
    "*END",
    "*",
    "*_TITLE",
    "$",
    "       1",
    "        ",
    "               1",
    "         1",
    "1, 2, 3",
    "1,,,,,,,,,,,,,,,",
];

const GMSH_TOKENS: &[&str] = &[
    "$MeshFormat",
    "$EndMeshFormat",
    "4.1 0 8",
    "4.1 1 8",
    "2.2 0 8",
    "$PhysicalNames",
    "$EndPhysicalNames",
    "$Entities",
    "$EndEntities",
    "$Nodes",
    "$EndNodes",
    "$Elements",
    "$EndElements",
    "$Periodic",
    "$End",
    "$",
    "\"name\"",
    "\"",
    "1 1 1 1",
    "3 1 5 1",
    "2 1 3 1",
    "3 1 1 1",
    "0 0 0 0",
];

/// A 3 × 2 × 1 block with its face sets, as the keyword writer gives it (free format).
fn block() -> Mesh {
    generate::block([0.0; 3], [0.3, 0.2, 0.1], [3, 2, 1], [1.0; 3], None).expect("block mesh")
}

/// A unit cube in fixed-width cards: a set, an SPC on it, an unknown keyword and a
/// two-line element.
const FIXED_CUBE: &str = "\
*KEYWORD
$ a unit cube in fixed format
*NODE
       1             0.0             0.0             0.0
       2             1.0             0.0             0.0
       3             1.0             1.0             0.0
       4             0.0             1.0             0.0
       5             0.0             0.0             1.0       0       0
       6             1.0             0.0             1.0       4       0
       7             1.0             1.0             1.0
       8             0.0             1.0             1.0
*PART_TITLE
cube
         1         1         1
*SECTION_SOLID
         1         1
*ELEMENT_SOLID
      10       1
       1       2       3       4       5       6       7       8
*SET_NODE_LIST_TITLE
bottom
         7
         1         2         3         4
*SET_SEGMENT
         8
         1         4         3         2
*BOUNDARY_SPC_SET
         7         0         0         0         1
*BOUNDARY_SPC_NODE
         8         0         1         1         1
*CONTROL_TERMINATION
1.0
*END
";

fn keyword_seeds() -> Vec<String> {
    vec![FIXED_CUBE.to_owned(), keyword::write(&block(), "block")]
}

/// `mesh` as a Gmsh 4.1 ASCII file: one volume entity (physical `body`) holding the
/// hexahedra, one surface entity (physical `xmin`) holding the quadrangles of face set
/// `xmin`.
fn write_msh(mesh: &Mesh) -> String {
    let quads = &mesh.segment_sets["xmin"];
    let n = mesh.positions.len();
    let mut s = String::from(
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n2 1 \"xmin\"\n3 2 \"body\"\n$EndPhysicalNames\n",
    );
    s.push_str("$Entities\n0 0 1 1\n1 0 0 0 0 1 1 1 1 0\n1 0 0 0 1 1 1 1 2 0\n$EndEntities\n");
    let _ = writeln!(s, "$Nodes\n1 {n} 1 {n}\n3 1 0 {n}");
    for k in 1..=n {
        let _ = writeln!(s, "{k}");
    }
    for p in &mesh.positions {
        let _ = writeln!(s, "{:?} {:?} {:?}", p[0], p[1], p[2]);
    }
    let (q, h) = (quads.len(), mesh.elements.len());
    let _ = writeln!(
        s,
        "$EndNodes\n$Elements\n2 {} 1 {}\n2 1 3 {q}",
        q + h,
        q + h
    );
    for (k, quad) in quads.iter().enumerate() {
        let nodes: Vec<String> = quad.iter().map(|&i| (i + 1).to_string()).collect();
        let _ = writeln!(s, "{} {}", k + 1, nodes.join(" "));
    }
    let _ = writeln!(s, "3 1 5 {h}");
    for (k, conn) in mesh.elements.iter().enumerate() {
        let nodes: Vec<String> = conn.iter().map(|&i| (i + 1).to_string()).collect();
        let _ = writeln!(s, "{} {}", q + k + 1, nodes.join(" "));
    }
    s.push_str("$EndElements\n");
    s
}

fn gmsh_seeds() -> Vec<String> {
    let block = write_msh(&block());
    // The same with a section the reader skips and a point element it skips.
    let extra = block
        .replace(
            "$Entities",
            "$Comments\nwritten by hand\n$EndComments\n$Entities",
        )
        .replace("$Elements\n2 ", "$Elements\n3 ")
        .replace("\n3 1 5 ", "\n0 1 15 1\n99 1\n3 1 5 ");
    vec![block, extra]
}

/// A mesh a reader returned is one the solver can index without a check.
fn check_mesh(m: &Mesh) -> Verdict {
    let n = m.positions.len();
    let in_range = |i: &u32| (*i as usize) < n;
    if m.node_ids.len() != n
        || m.element_ids.len() != m.elements.len()
        || m.element_part.len() != m.elements.len()
    {
        return Err("array lengths differ".to_owned());
    }
    if !m.elements.iter().flatten().all(in_range)
        || !m.node_sets.values().flatten().all(in_range)
        || !m.segment_sets.values().flatten().flatten().all(in_range)
        || !m.spc.iter().all(|(i, _)| in_range(i))
    {
        return Err("a node index is out of range".to_owned());
    }
    if let Some(p) = m
        .positions
        .iter()
        .find(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(format!("a node at {p:?} is not finite"));
    }
    Ok(())
}

fn check_error(e: &MeshError, file: &Path, text: &str) -> Verdict {
    let shown = e.to_string();
    if e.file != file || !shown.starts_with(&file.display().to_string()) {
        return Err(format!("error does not name {}: {shown}", file.display()));
    }
    if shown.contains('\n') || e.message.trim().is_empty() {
        return Err(format!("error is not one non-empty line: {shown:?}"));
    }
    match e.line {
        None if !WHOLE_FILE_ERRORS.contains(&e.message.as_str()) => {
            Err(format!("error without a line: {shown}"))
        }
        Some(line) if line == 0 || line > text.lines().count() + 1 => Err(format!(
            "line {line} is outside the file ({} lines): {shown}",
            text.lines().count()
        )),
        _ => Ok(()),
    }
}

type Reader = fn(&str, &Path) -> Result<(Mesh, Vec<String>), MeshError>;

fn check_read(read: Reader, file: &Path, text: &str) -> Verdict {
    match read(text, file) {
        Ok((mesh, _warnings)) => check_mesh(&mesh),
        Err(e) => check_error(&e, file, text),
    }
}

#[test]
fn seeds_are_valid_meshes() {
    let [cube, block] = &keyword_seeds()[..] else {
        panic!("two keyword seeds")
    };
    let (m, _) = keyword::parse(cube, Path::new("cube.k")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.node_sets["bottom"], vec![0, 1, 2, 3]);
    assert_eq!(m.segment_sets["8"].len(), 1);
    assert_eq!(m.spc.len(), 6, "{:?}", m.spc);
    let (m, _) = keyword::parse(block, Path::new("block.k")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((m.elements.len(), m.segment_sets.len()), (6, 6));
    for text in gmsh_seeds() {
        let (m, w) = gmsh::parse(&text, Path::new("seed.msh")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.elements.len(), 6);
        assert_eq!(m.segment_sets["xmin"].len(), 2);
        assert_eq!(m.node_sets["body"].len(), 24);
        assert!(w.len() <= 2, "{w:?}");
    }
}

#[test]
fn keyword_reader_survives_fuzzing() {
    let inputs = text_inputs(keyword_seeds(), KEYWORD_TOKENS);
    let check = |text: &String| check_read(keyword::parse, Path::new("fuzz.k"), text);
    fuzz(
        "keyword",
        DEFAULT_CASES,
        env!("CARGO_TARGET_TMPDIR"),
        inputs,
        check,
    );
}

#[test]
fn gmsh_reader_survives_fuzzing() {
    let inputs = text_inputs(gmsh_seeds(), GMSH_TOKENS);
    let check = |text: &String| check_read(gmsh::parse, Path::new("fuzz.msh"), text);
    fuzz(
        "gmsh",
        DEFAULT_CASES,
        env!("CARGO_TARGET_TMPDIR"),
        inputs,
        check,
    );
}

/// `ok-*` files are read; `err-*` files are rejected naming the file and a line.
fn check_corpus(folder: &str, read: Reader, file: &Path) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/corpus")
        .join(folder);
    for (name, text) in corpus(&dir) {
        match read(&text, file) {
            Ok((mesh, _)) => {
                assert!(
                    name.starts_with("ok-"),
                    "{folder}/{name}: read without an error"
                );
                if let Err(broken) = check_mesh(&mesh) {
                    panic!("{folder}/{name}: {broken}");
                }
            }
            Err(e) => {
                assert!(name.starts_with("err-"), "{folder}/{name}: {e}");
                assert!(e.line.is_some(), "{folder}/{name}: no line in `{e}`");
                if let Err(broken) = check_error(&e, file, &text) {
                    panic!("{folder}/{name}: {broken}");
                }
            }
        }
    }
}

#[test]
fn corpus_keyword_files_keep_the_contract() {
    check_corpus("keyword", keyword::parse, Path::new("corpus.k"));
}

#[test]
fn corpus_gmsh_files_keep_the_contract() {
    check_corpus("gmsh", gmsh::parse, Path::new("corpus.msh"));
}
