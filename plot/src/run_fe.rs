//! The FE von Mises fringes of a run folder: one per body (the parts that share nodes),
//! seen along the mesh's thinnest axis.
use super::*;

/// The parts of a frame (its `part` cell values, ascending) grouped into bodies: two
/// parts are one body when an element of each shares a node. Bodies come ordered by
/// their first part.
pub(super) fn bodies(f: &Frame, parts: &[f64]) -> Vec<Vec<f64>> {
    let Some(part) = f.cell_array("part").filter(|v| v.components == 1) else {
        return vec![parts.to_vec()];
    };
    let slot = |p: f64| parts.iter().position(|&q| q == p);
    let mut root: Vec<usize> = (0..parts.len()).collect();
    fn find(root: &mut [usize], mut i: usize) -> usize {
        while root[i] != i {
            root[i] = root[root[i]];
            i = root[i];
        }
        i
    }
    let mut owner: Vec<Option<usize>> = vec![None; f.points.len()];
    for (e, nodes) in f.cells().enumerate() {
        let Some(mine) = slot(part.values[e]) else {
            continue;
        };
        for &n in nodes {
            match owner[n] {
                None => owner[n] = Some(mine),
                Some(other) => {
                    let (a, b) = (find(&mut root, mine), find(&mut root, other));
                    root[a.max(b)] = a.min(b);
                }
            }
        }
    }
    let mut groups: Vec<Vec<f64>> = Vec::new();
    let mut group_of_root = vec![usize::MAX; parts.len()];
    for (i, &p) in parts.iter().enumerate() {
        let r = find(&mut root, i);
        if group_of_root[r] == usize::MAX {
            group_of_root[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[group_of_root[r]].push(p);
    }
    groups
}

/// The fringe of one FE frame seen along `view`, of the elements whose `part` cell value
/// is one of `parts` (all elements for `None`): polygons and von Mises stress (MPa).
pub(super) fn fe_shapes(f: &Frame, view: usize, parts: Option<&[f64]>) -> (Shapes, Vec<f64>) {
    let (a, b, side) = plane(view);
    let nodal = f.point_array("von_mises").filter(|v| v.components == 1);
    let element = f.cell_array("von_mises").filter(|v| v.components == 1);
    let eroded = f.cell_array("eroded");
    let part = f.cell_array("part").filter(|v| v.components == 1);
    if f.offsets.is_empty() {
        let points = f.points.iter().map(|p| [p[a] * 1e3, p[b] * 1e3]).collect();
        let values = (0..f.points.len())
            .map(|i| nodal.map_or(f64::NAN, |v| v.values[i] * 1e-6))
            .collect();
        return (Shapes::Points(points), values);
    }
    let mut cells: Vec<(f64, Vec<[f64; 2]>, f64)> = Vec::new();
    for (e, nodes) in f.cells().enumerate() {
        let other_part = parts.is_some_and(|ps| part.is_some_and(|v| !ps.contains(&v.values[e])));
        if eroded.is_some_and(|er| er.values[e] != 0.0) || nodes.is_empty() || other_part {
            continue;
        }
        let value = match (element, nodal) {
            (Some(v), _) => v.values[e],
            (None, Some(v)) => nodes.iter().map(|&n| v.values[n]).sum::<f64>() / nodes.len() as f64,
            (None, None) => f64::NAN,
        };
        // Distance towards the viewer: the nearest element is drawn last.
        let near =
            side * nodes.iter().map(|&n| f.points[n][view]).sum::<f64>() / nodes.len() as f64;
        let corners = hull(
            nodes
                .iter()
                .map(|&n| [f.points[n][a] * 1e3, f.points[n][b] * 1e3])
                .collect(),
        );
        cells.push((near, corners, value * 1e-6));
    }
    cells.sort_by(|x, y| x.0.total_cmp(&y.0));
    let values = cells.iter().map(|c| c.2).collect();
    (
        Shapes::Polygons(cells.into_iter().map(|c| c.1).collect()),
        values,
    )
}

pub(super) fn fe_plots(
    pvd: &Path,
    out: &Path,
    options: &RunPlotOptions,
    written: &mut Vec<PathBuf>,
) -> Result<(), PlotError> {
    let entries = read_pvd(pvd)?;
    let chosen = choose(&entries, options.times.as_deref(), options.max_frames);
    let mut frames = Vec::with_capacity(chosen.len());
    for &i in &chosen {
        frames.push((
            entries[i].time,
            read_frame(&entries[i].file, Some(&["von_mises", "eroded", "part"]))?,
        ));
    }
    let Some((_, first)) = frames.first() else {
        return Ok(());
    };
    let view = options.fe_view.map_or_else(
        || {
            let extent = |k: usize| {
                let (lo, hi) = crate::canvas::span(first.points.iter().map(|p| p[k]), false);
                hi - lo
            };
            (0..3)
                .min_by(|&i, &j| extent(i).total_cmp(&extent(j)))
                .unwrap_or(2)
        },
        Axis::index,
    );
    let mut parts: Vec<f64> = first
        .cell_array("part")
        .filter(|v| v.components == 1)
        .map(|v| v.values.clone())
        .unwrap_or_default();
    parts.sort_by(f64::total_cmp);
    parts.dedup();
    let name = |p: f64| {
        usize::try_from(p as i64)
            .ok()
            .and_then(|i| options.fe_part_names.get(i))
            .cloned()
            .unwrap_or_else(|| format!("part {p}"))
    };
    let bodies = bodies(first, &parts);
    let selections: Vec<(Option<Vec<f64>>, String)> = if bodies.len() < 2 {
        vec![(None, String::new())]
    } else {
        bodies
            .into_iter()
            .map(|b| {
                let names: Vec<String> = b.iter().map(|&p| name(p)).collect();
                (Some(b), names.join("+"))
            })
            .collect()
    };
    let (h, v, _) = plane(view);
    let tags = time_tags(&frames.iter().map(|f| f.0).collect::<Vec<_>>());
    for (part, name) in selections {
        let shapes: Vec<_> = frames
            .iter()
            .map(|(_, f)| fe_shapes(f, view, part.as_deref()))
            .collect();
        let top = crate::canvas::span(shapes.iter().flat_map(|s| s.1.iter().copied()), false).1;
        let (file, of) = if part.is_some() {
            let safe: String = name
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '-' || c == '+' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect();
            (
                format!("von_mises_{safe}_"),
                format!(" of {}", name.replace('+', " + ")),
            )
        } else {
            ("von_mises_".to_owned(), String::new())
        };
        for (((t, _), (shapes, values)), tag) in frames.iter().zip(shapes).zip(&tags) {
            let path = out.join(format!("{file}{tag}.png"));
            crate::fringe(
                &path,
                &Fringe {
                    title: format!(
                        "FE von Mises stress{of} at {:.2} µs, seen along {}",
                        t * 1e6,
                        Axis::name(view)
                    ),
                    x_label: format!("{} (mm)", Axis::name(h)),
                    y_label: format!("{} (mm)", Axis::name(v)),
                    shapes,
                    values,
                    label: "von Mises stress (MPa)".into(),
                    range: Some((0.0, top.max(0.0))),
                    size: options.size,
                },
            )?;
            written.push(path);
        }
    }
    Ok(())
}
