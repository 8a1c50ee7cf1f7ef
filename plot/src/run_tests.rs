//! Tests of `plots_for_run` on a small run folder written in the solvers' layouts.

use std::fmt::Write as _;

use super::fe::{bodies, fe_shapes};
use super::*;
use crate::canvas::tests::{png_size, test_dir};

/// One particle: part, position (m), velocity (m/s), mass (kg).
type Particle = (u16, [f64; 3], [f64; 3], f64);

/// A frame in the layout of sph-solver's `write_vtp` (the arrays the plots read, and
/// one they skip).
fn vtp(time: f64, particles: &[Particle]) -> String {
    let n = particles.len();
    let mut s = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{time:e}</DataArray>\n    </FieldData>\n    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n      <PointData Scalars=\"pressure\" Vectors=\"velocity\">\n        <DataArray type=\"UInt16\" Name=\"part_id\" format=\"ascii\">\n"
    );
    for p in particles {
        let _ = write!(s, "{} ", p.0);
    }
    s.push_str("\n        </DataArray>\n        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for p in particles {
        let _ = writeln!(s, "{:.6e} {:.6e} {:.6e}", p.2[0], p.2[1], p.2[2]);
    }
    s.push_str("        </DataArray>\n        <DataArray type=\"Float64\" Name=\"pressure\" format=\"ascii\">\n");
    for _ in particles {
        s.push_str("1e9 ");
    }
    s.push_str("\n        </DataArray>\n        <DataArray type=\"Float64\" Name=\"mass\" format=\"ascii\">\n");
    for p in particles {
        let _ = write!(s, "{:.6e} ", p.3);
    }
    s.push_str("\n        </DataArray>\n      </PointData>\n      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for p in particles {
        let _ = writeln!(s, "{:.9e} {:.9e} {:.9e}", p.1[0], p.1[1], p.1[2]);
    }
    s.push_str("        </DataArray>\n      </Points>\n      <Verts>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for i in 0..n {
        let _ = write!(s, "{i} ");
    }
    s.push_str("\n        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for i in 1..=n {
        let _ = write!(s, "{i} ");
    }
    s.push_str("\n        </DataArray>\n      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    s
}

/// A 2 × 2 × 1 hexahedron plate (1 mm elements, z from 2 to 3 mm) in the layout of
/// fem-solver's `vtu`; element `eroded` is marked eroded.
fn vtu(von_mises: [f64; 4], eroded: usize) -> String {
    vtu_with(von_mises, eroded, false)
}

/// `vtu`, or with `split` its last two cells on a copy of the nodes (two bodies).
fn vtu_with(von_mises: [f64; 4], eroded: usize, split: bool) -> String {
    let node = |i: usize, j: usize, k: usize| i + 3 * j + 9 * k;
    let copies = if split { 2 } else { 1 };
    let mut s = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{}\" NumberOfCells=\"4\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        18 * copies
    );
    for k in (0..2).cycle().take(2 * copies) {
        for j in 0..3 {
            for i in 0..3 {
                let _ = writeln!(
                    s,
                    "{:e} {:e} {:e}",
                    i as f64 * 1e-3,
                    j as f64 * 1e-3,
                    2e-3 + k as f64 * 1e-3
                );
            }
        }
    }
    s.push_str("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for j in 0..2 {
        for i in 0..2 {
            let copy = if split && j == 1 { 18 } else { 0 };
            let c: Vec<String> = [(0, 0), (1, 0), (1, 1), (0, 1)]
                .iter()
                .flat_map(|&(di, dj)| [node(i + di, j + dj, 0), node(i + di, j + dj, 1)])
                .map(|n| (n + copy).to_string())
                .collect();
            // VTK order: the four bottom corners, then the four top ones.
            let _ = writeln!(
                s,
                "{} {} {} {} {} {} {} {}",
                c[0], c[2], c[4], c[6], c[1], c[3], c[5], c[7]
            );
        }
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n8\n16\n24\n32\n</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n12\n12\n12\n12\n</DataArray>\n</Cells>\n<PointData Vectors=\"velocity\">\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for _ in 0..18 * copies {
        s.push_str("0e0 0e0 1e0\n");
    }
    s.push_str("</DataArray>\n</PointData>\n<CellData Scalars=\"von_mises\">\n<DataArray type=\"Float64\" Name=\"von_mises\" format=\"ascii\">\n");
    for v in von_mises {
        let _ = writeln!(s, "{v:e}");
    }
    s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"eroded\" format=\"ascii\">\n");
    for e in 0..4 {
        let _ = writeln!(s, "{}", u8::from(e == eroded));
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int32\" Name=\"part\" format=\"ascii\">\n0\n0\n0\n0\n</DataArray>\n</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

fn pvd(frames: &[(f64, &str)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for (t, f) in frames {
        let _ = writeln!(s, "<DataSet timestep=\"{t:.9e}\" part=\"0\" file=\"{f}\"/>");
    }
    s + "</Collection>\n</VTKFile>\n"
}

/// A projectile (part 0, 1 km/s along +z, centred at z = −1 mm) and a plate at rest
/// (part 1: layers at z = 0.25 … 1.75 mm, spacing 0.5 mm, so its rear face is at
/// 2 mm); at `late` the projectile and part of the plate lie beyond the rear face.
fn particles(late: bool) -> Vec<Particle> {
    let mut p = Vec::new();
    for i in 0..4 {
        for k in 0..4 {
            let z = if late { 5e-3 } else { -1e-3 } + k as f64 * 0.25e-3;
            p.push((0, [i as f64 * 0.25e-3, 0.0, z], [0.0, 0.0, 1000.0], 1e-6));
        }
    }
    for i in 0..10 {
        for k in 0..4 {
            let mut z = 0.25e-3 + k as f64 * 0.5e-3;
            let mut v = 0.0;
            if late && i < 3 {
                z += 1e-3;
                v = 400.0;
            }
            p.push((1, [i as f64 * 0.5e-3, 0.0, z], [0.0, 0.0, v], 2e-6));
        }
    }
    p
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

/// A coupled run folder: top-level history and metrics, `sph/` and `fem/` series and
/// gauges.
fn coupled_run(name: &str) -> PathBuf {
    let dir = test_dir(name);
    write(
        &dir.join("history.csv"),
        "t_s,dt_s,sph_kinetic_j,fe_internal_j,total_j,active_particles\n0,1e-9,8.0,0,8.0,56\n1e-6,1e-9,6.0,1.9,7.9,56\n2e-6,1e-9,5.0,3.0,8.0,56\n",
    );
    write(&dir.join("metrics.json"), "{\"symmetry_fraction\": 0.25}\n");
    write(
        &dir.join("sph/gauges.csv"),
        "t,g_vx,g_vy,g_vz,g_pressure,g_sxx,g_syy,g_szz\n0,0,0,0,0,0,0,0\n1e-6,0,0,2,1e7,-1e7,-1e7,-2e7\n",
    );
    write(
        &dir.join("fem/gauges.csv"),
        "t_s,r.pressure_pa,r.von_mises_pa,r.sxx_pa,r.syy_pa,r.szz_pa,r.vx_m_s,r.vy_m_s,r.vz_m_s\n1e-9,0,0,0,0,0,0,0,0\n2e-6,5e6,1e7,0,0,-1e7,0,0,1\n",
    );
    write(
        &dir.join("sph/particles.pvd"),
        &pvd(&[(0.0, "particles_0000.vtp"), (2e-6, "particles_0001.vtp")]),
    );
    write(
        &dir.join("sph/particles_0000.vtp"),
        &vtp(0.0, &particles(false)),
    );
    write(
        &dir.join("sph/particles_0001.vtp"),
        &vtp(2e-6, &particles(true)),
    );
    write(
        &dir.join("fem/fem.pvd"),
        &pvd(&[(0.0, "fem_0000.vtu"), (2e-6, "fem_0001.vtu")]),
    );
    write(&dir.join("fem/fem_0000.vtu"), &vtu([0.0; 4], 9));
    write(&dir.join("fem/fem_0001.vtu"), &vtu([1e8, 2e8, 3e8, 4e8], 3));
    dir
}

#[test]
fn coupled_run_folder_gives_every_plot() {
    let dir = coupled_run("run-coupled");
    let options = RunPlotOptions {
        part_names: vec!["projectile".into(), "plate".into()],
        ..Default::default()
    };
    let written = plots_for_run(&dir, &options).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| {
            p.strip_prefix(dir.join("plots"))
                .unwrap()
                .display()
                .to_string()
        })
        .collect();
    assert_eq!(
        names,
        [
            "energy.png",
            "gauges_sph.png",
            "gauges_fem.png",
            "side_view_part_0.png",
            "side_view_velocity_0.png",
            "side_view_part_2.png",
            "side_view_velocity_2.png",
            "mass_velocity.png",
            "von_mises_0.png",
            "von_mises_2.png",
        ]
    );
    for p in &written {
        let (w, h) = png_size(p);
        assert!(
            w >= 200 && h >= 150 && w <= 1200 && h <= 1600,
            "{}: {w} × {h}",
            p.display()
        );
    }
    assert_eq!(png_size(&written[0]), (1200, 800));
    assert_eq!(
        png_size(&written[1]),
        (1200, 1600),
        "stress and velocity panels"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn first_frame_gives_impact_speed_and_rear_face() {
    let dir = coupled_run("run-detect");
    let entries = read_pvd(&dir.join("sph/particles.pvd")).unwrap();
    let first = load_particles(&entries[0], Axis::Z.index()).unwrap();
    let (speed, rear) = detect(&first);
    assert!((speed.unwrap() - 1000.0).abs() < 1e-9, "{speed:?}");
    assert!((rear.unwrap() - 2e-3).abs() < 1e-12, "{rear:?}");
    let late = load_particles(&entries[1], Axis::Z.index()).unwrap();
    // At 2 µs nothing is at rest ahead of the (moved) projectile: no debris plane.
    assert_eq!(detect(&late).1, None);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn frames_are_chosen_evenly_or_by_time() {
    let entries: Vec<PvdEntry> = (0..11)
        .map(|i| PvdEntry {
            time: i as f64 * 2e-6,
            file: PathBuf::from(format!("particles_{i:04}.vtp")),
        })
        .collect();
    assert_eq!(choose(&entries, None, 6), [0, 2, 4, 6, 8, 10]);
    assert_eq!(choose(&entries, None, 20).len(), 11);
    assert_eq!(choose(&entries, None, 1), [10]);
    assert!(choose(&entries, None, 0).is_empty());
    assert_eq!(
        choose(&entries, Some(&[5.1e-6, 4.9e-6, 1.0, f64::NAN]), 6),
        [2, 3, 10]
    );
    assert!(choose(&[], None, 6).is_empty());
    assert_eq!(
        time_tags(&[0.0, 1.5e-6, 1.50001e-6, 2e-5]),
        ["0", "1.5", "1.5_2", "20"]
    );
}

#[test]
fn empty_and_missing_folders() {
    let dir = test_dir("run-empty");
    assert!(
        plots_for_run(&dir, &RunPlotOptions::default())
            .unwrap()
            .is_empty()
    );
    assert!(dir.join("plots").is_dir());
    let missing = dir.join("no-such-run");
    let e = plots_for_run(&missing, &RunPlotOptions::default()).unwrap_err();
    assert!(e.to_string().contains("no-such-run"), "{e}");
    // An empty series and a history without rows still give (empty) plots.
    write(&dir.join("particles.pvd"), &pvd(&[]));
    write(&dir.join("history.csv"), "t,kinetic_j\n");
    let written = plots_for_run(&dir, &RunPlotOptions::default()).unwrap();
    assert_eq!(written, [dir.join("plots/energy.png")]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn unreadable_frame_is_an_error_naming_it() {
    let dir = coupled_run("run-bad");
    write(
        &dir.join("sph/particles_0001.vtp"),
        "<VTKFile><PolyData><Piece NumberOfPoints=\"3\">",
    );
    let e = plots_for_run(&dir, &RunPlotOptions::default()).unwrap_err();
    assert!(e.to_string().contains("particles_0001.vtp"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn given_options_replace_detection() {
    let dir = coupled_run("run-options");
    let options = RunPlotOptions {
        times: Some(vec![2e-6]),
        z_rear: Some(0.0),
        impact_speed: Some(500.0),
        fe_view: Some(Axis::Y),
        ..Default::default()
    };
    let written = plots_for_run(&dir, &options).unwrap();
    let has = |n: &str| written.iter().any(|p| p.ends_with(n));
    assert!(has("side_view_part_2.png") && !has("side_view_part_0.png"));
    assert!(has("mass_velocity.png") && has("von_mises_2.png"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn projected_hexahedra_are_their_outlines() {
    let cube: Vec<[f64; 2]> = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        .iter()
        .cycle()
        .take(8)
        .copied()
        .collect();
    assert_eq!(hull(cube), [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    assert_eq!(hull(vec![[1.0, 1.0]; 8]).len(), 1);
    let f = read_frame_text(&vtu([1e8, 2e8, 3e8, 4e8], 0));
    let (shapes, values) = fe_shapes(&f, 2, None);
    let Shapes::Polygons(p) = shapes else {
        panic!("cells give polygons")
    };
    assert_eq!(p.len(), 3, "the eroded element is left out");
    assert_eq!(values, [200.0, 300.0, 400.0]);
    assert!(p.iter().all(|q| q.len() == 4));
}

/// `vtu` with the cells in parts 0, 0, 1, 1; with `split` each part on its own nodes.
fn two_part_vtu(von_mises: [f64; 4], split: bool) -> String {
    vtu_with(von_mises, 9, split).replace(
        "Name=\"part\" format=\"ascii\">\n0\n0\n0\n0\n",
        "Name=\"part\" format=\"ascii\">\n0\n0\n1\n1\n",
    )
}

/// Two hexahedra of parts 0 and 1, side by side along x, either sharing their face at
/// x = 1 mm or each with its own nodes.
fn two_hexahedra(shared: bool) -> Frame {
    let mut points = Vec::new();
    for (x0, x1) in [(0.0, 1e-3), (1e-3, 2e-3)] {
        for z in [0.0, 1e-3] {
            for (x, y) in [(x0, 0.0), (x1, 0.0), (x1, 1e-3), (x0, 1e-3)] {
                points.push([x, y, z]);
            }
        }
    }
    // Nodes of the second hexahedron on x = 1 mm (its corners 0, 3, 4, 7) are the
    // first one's corners 1, 2, 5, 6 when shared.
    let second: Vec<usize> = (8..16)
        .map(|n| match (shared, n - 8) {
            (true, 0) => 1,
            (true, 3) => 2,
            (true, 4) => 5,
            (true, 7) => 6,
            _ => n,
        })
        .collect();
    Frame {
        path: PathBuf::from("two.vtu"),
        time: None,
        points,
        point_data: Vec::new(),
        cell_data: vec![
            crate::vtk::DataArray {
                name: "von_mises".into(),
                components: 1,
                values: vec![1e6, 2e6],
            },
            crate::vtk::DataArray {
                name: "part".into(),
                components: 1,
                values: vec![0.0, 1.0],
            },
        ],
        connectivity: (0..8).chain(second).collect(),
        offsets: vec![8, 16],
    }
}

#[test]
fn parts_that_share_nodes_are_one_body() {
    assert_eq!(bodies(&two_hexahedra(true), &[0.0, 1.0]), [vec![0.0, 1.0]]);
    assert_eq!(
        bodies(&two_hexahedra(false), &[0.0, 1.0]),
        [vec![0.0], vec![1.0]]
    );
    let f = two_hexahedra(false);
    assert_eq!(fe_shapes(&f, 2, Some(&[1.0])).1, [2.0]);
    assert_eq!(fe_shapes(&f, 2, Some(&[0.0, 1.0])).1.len(), 2);
}

#[test]
fn each_fe_body_gets_its_own_fringe() {
    let f = read_frame_text(&two_part_vtu([1e8, 2e8, 3e8, 4e8], true));
    assert_eq!(fe_shapes(&f, 2, Some(&[1.0])).1, [300.0, 400.0]);
    assert_eq!(fe_shapes(&f, 2, Some(&[0.0])).1, [100.0, 200.0]);
    assert_eq!(fe_shapes(&f, 2, None).1.len(), 4);

    let fringes = |split: bool| {
        let dir = coupled_run(if split {
            "run-fe-bodies"
        } else {
            "run-fe-parts"
        });
        write(
            &dir.join("fem/fem_0000.vtu"),
            &two_part_vtu([0.0; 4], split),
        );
        write(
            &dir.join("fem/fem_0001.vtu"),
            &two_part_vtu([1e8, 2e8, 3e8, 4e8], split),
        );
        let options = RunPlotOptions {
            fe_part_names: vec!["bumper-fe".into()],
            ..Default::default()
        };
        let written = plots_for_run(&dir, &options).unwrap();
        let _ = std::fs::remove_dir_all(dir);
        written
            .iter()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .filter(|n| n.starts_with("von_mises"))
            .collect::<Vec<String>>()
    };
    assert_eq!(
        fringes(true),
        [
            "von_mises_bumper-fe_0.png",
            "von_mises_bumper-fe_2.png",
            "von_mises_part_1_0.png",
            "von_mises_part_1_2.png"
        ]
    );
    // Sharing nodes, the two parts are one body: one fringe of the whole mesh.
    assert_eq!(fringes(false), ["von_mises_0.png", "von_mises_2.png"]);
}

#[test]
fn nearer_elements_cover_farther_ones() {
    // Two hexahedra stacked along z (z from 0 to 1 and 1 to 2 mm), von Mises 1 and 2 MPa.
    let mut points = Vec::new();
    for k in 0..3 {
        for &(x, y) in &[(0.0, 0.0), (1e-3, 0.0), (1e-3, 1e-3), (0.0, 1e-3)] {
            points.push([x, y, k as f64 * 1e-3]);
        }
    }
    let f = Frame {
        path: PathBuf::from("stack.vtu"),
        time: None,
        points,
        point_data: Vec::new(),
        cell_data: vec![crate::vtk::DataArray {
            name: "von_mises".into(),
            components: 1,
            values: vec![1e6, 2e6],
        }],
        connectivity: (0..8).chain(4..12).collect(),
        offsets: vec![8, 16],
    };
    // Seen along z with x right and y up the viewer is on the +z side: the upper
    // element is drawn last.
    assert_eq!(fe_shapes(&f, 2, None).1, [1.0, 2.0]);
}

fn read_frame_text(text: &str) -> Frame {
    let dir = test_dir("run-frame");
    let path = dir.join("fem_0000.vtu");
    write(&path, text);
    let f = read_frame(&path, Some(&["von_mises", "eroded", "part"])).unwrap();
    let _ = std::fs::remove_dir_all(dir);
    f
}

#[test]
fn gauge_columns_by_quantity() {
    assert_eq!(
        gauge_quantity("incident_pressure"),
        Some(("incident_pressure".into(), true))
    );
    assert_eq!(
        gauge_quantity("transmitted.von_mises_pa"),
        Some(("transmitted.von_mises".into(), true))
    );
    assert_eq!(
        gauge_quantity("transmitted.vz_m_s"),
        Some(("transmitted.vz".into(), false))
    );
    assert_eq!(
        gauge_quantity("incident_vx"),
        Some(("incident_vx".into(), false))
    );
    assert_eq!(gauge_quantity("t_s"), None);
}
