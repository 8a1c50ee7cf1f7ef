//! Maps at equal aspect ratio: point clouds coloured by category or scalar (the debris
//! side view) and scalar fields on polygons or points (the FE fringe).

use std::path::Path;

use plotters::prelude::*;

use crate::PlotError;
use crate::canvas::{
    self, Area, COLOUR_BAR_WIDTH, DrawResult, LEGEND_WIDTH, Size, Swatch, colour_of, font, palette,
    render, span, tick,
};

/// How the points of a [`SideView`] are coloured.
#[derive(Clone, Debug, PartialEq)]
pub enum Colouring {
    /// By category: `category[i]` indexes `names` (a missing name shows as
    /// "part N"); one distinct colour and legend entry per category present.
    Category {
        /// Category index of each point, into `names`.
        category: Vec<usize>,
        /// Legend name of each category.
        names: Vec<String>,
    },
    /// By a scalar per point on a colour map, with a colour bar titled `label`.
    Scalar {
        /// The scalar of each point, in the colour bar's unit.
        values: Vec<f64>,
        /// Colour-bar title, with its unit.
        label: String,
        /// Colour range; `None` = the finite range of `values`. Values outside are
        /// clamped to the ends, NaN is grey.
        range: Option<(f64, f64)>,
    },
}

/// A point cloud in a plane, e.g. particles projected onto (z, x) in mm.
#[derive(Clone, Debug, PartialEq)]
pub struct SideView {
    /// Title above the map.
    pub title: String,
    /// Horizontal axis label, with its unit.
    pub x_label: String,
    /// Vertical axis label, with its unit.
    pub y_label: String,
    /// `[horizontal, vertical]` of every point, in the axis labels' unit.
    pub points: Vec<[f64; 2]>,
    /// How the points are coloured.
    pub colouring: Colouring,
    /// Shown ranges (widened to equal aspect ratio); `None` = the points' own, so
    /// that frames of one series can share axes by passing the same ranges.
    pub x_range: Option<(f64, f64)>,
    /// Shown vertical range, as `x_range`.
    pub y_range: Option<(f64, f64)>,
    /// Image size; 1200 × 800 px by default.
    pub size: Size,
}

/// The shapes a [`Fringe`] colours, in the axis labels' unit.
#[derive(Clone, Debug, PartialEq)]
pub enum Shapes {
    /// Filled polygons (projected elements), drawn in order: later ones cover earlier.
    Polygons(Vec<Vec<[f64; 2]>>),
    /// Points (nodes, particles), drawn as small squares.
    Points(Vec<[f64; 2]>),
}

impl Shapes {
    fn len(&self) -> usize {
        match self {
            Self::Polygons(p) => p.len(),
            Self::Points(p) => p.len(),
        }
    }
}

/// A scalar field over 2D shapes with a colour bar, e.g. von Mises stress over a plate.
#[derive(Clone, Debug, PartialEq)]
pub struct Fringe {
    /// Title above the map.
    pub title: String,
    /// Horizontal axis label, with its unit.
    pub x_label: String,
    /// Vertical axis label, with its unit.
    pub y_label: String,
    /// The polygons or points coloured, one per value.
    pub shapes: Shapes,
    /// One value per shape.
    pub values: Vec<f64>,
    /// Colour-bar title, with its unit.
    pub label: String,
    /// Colour range; `None` = the finite range of `values`.
    pub range: Option<(f64, f64)>,
    /// Image size; 1200 × 800 px by default.
    pub size: Size,
}

/// Writes the side view `view` to `path` as a PNG and returns its size: `view.size`
/// with the height (or width) cut to what the data need at equal aspect ratio. 1e5
/// points take well under a second.
pub fn scatter_side_view(path: &Path, view: &SideView) -> Result<Size, PlotError> {
    let n = view.points.len();
    let strip = match &view.colouring {
        Colouring::Category { category, names } => {
            if category.len() != n {
                return Err(PlotError::invalid(
                    path,
                    format!("{} categories for {n} points", category.len()),
                ));
            }
            Strip::Legend(category_order(category, names))
        }
        Colouring::Scalar {
            values,
            label,
            range,
        } => {
            if values.len() != n {
                return Err(PlotError::invalid(
                    path,
                    format!("{} values for {n} points", values.len()),
                ));
            }
            Strip::ColourBar(colour_range(values, *range), label.clone())
        }
    };
    let frame = Frame {
        title: &view.title,
        x_label: &view.x_label,
        y_label: &view.y_label,
        x: view.x_range.unwrap_or_else(|| points_span(&view.points, 0)),
        y: view.y_range.unwrap_or_else(|| points_span(&view.points, 1)),
    };
    let size = fit(view.size, frame.x, frame.y, strip.width());
    render(path, size, |root| {
        draw_map(root, &frame, &strip, |ctx| {
            let side = square_side(n);
            match (&view.colouring, &strip) {
                (Colouring::Category { category, .. }, Strip::Legend(groups)) => {
                    for (c, _, _) in groups {
                        let colour = palette(*c);
                        squares(
                            ctx,
                            view.points
                                .iter()
                                .zip(category)
                                .filter(|(_, k)| *k == c)
                                .map(|(p, _)| (*p, colour)),
                            side,
                        )?;
                    }
                }
                (Colouring::Scalar { values, .. }, Strip::ColourBar(range, _)) => {
                    let mut order: Vec<usize> = (0..n).collect();
                    order.sort_by(|&a, &b| key(values[a]).total_cmp(&key(values[b])));
                    squares(
                        ctx,
                        order
                            .into_iter()
                            .map(|i| (view.points[i], colour_of(values[i], *range))),
                        side,
                    )?;
                }
                _ => {}
            }
            Ok(n > 0)
        })
    })?;
    Ok(size)
}

/// Writes the fringe `f` to `path` as a PNG and returns its size: `f.size` with the
/// height (or width) cut to what the shapes need at equal aspect ratio.
pub fn fringe(path: &Path, f: &Fringe) -> Result<Size, PlotError> {
    let n = f.shapes.len();
    if f.values.len() != n {
        return Err(PlotError::invalid(
            path,
            format!("{} values for {n} shapes", f.values.len()),
        ));
    }
    let range = colour_range(&f.values, f.range);
    let corners: Vec<[f64; 2]> = match &f.shapes {
        Shapes::Polygons(p) => p.iter().flatten().copied().collect(),
        Shapes::Points(p) => p.clone(),
    };
    let frame = Frame {
        title: &f.title,
        x_label: &f.x_label,
        y_label: &f.y_label,
        x: points_span(&corners, 0),
        y: points_span(&corners, 1),
    };
    let strip = Strip::ColourBar(range, f.label.clone());
    let size = fit(f.size, frame.x, frame.y, strip.width());
    render(path, size, |root| {
        draw_map(root, &frame, &strip, |ctx| {
            match &f.shapes {
                Shapes::Polygons(polygons) => {
                    let outline = n < 3000;
                    for (poly, &v) in polygons.iter().zip(&f.values) {
                        if poly.len() < 3 || poly.iter().flatten().any(|c| !c.is_finite()) {
                            continue;
                        }
                        let corners: Vec<(f64, f64)> = poly.iter().map(|p| (p[0], p[1])).collect();
                        ctx.draw_series(std::iter::once(Polygon::new(
                            corners.clone(),
                            colour_of(v, range).filled(),
                        )))?;
                        if outline {
                            let mut ring = corners;
                            ring.push(ring[0]);
                            ctx.draw_series(std::iter::once(PathElement::new(
                                ring,
                                RGBColor(60, 60, 60).mix(0.5).stroke_width(1),
                            )))?;
                        }
                    }
                }
                Shapes::Points(points) => {
                    let side = square_side(n);
                    squares(
                        ctx,
                        points
                            .iter()
                            .zip(&f.values)
                            .map(|(p, &v)| (*p, colour_of(v, range))),
                        side,
                    )?;
                }
            }
            Ok(n > 0)
        })
    })?;
    Ok(size)
}

/// Sort key that puts NaN first, so that it is drawn under everything else.
fn key(v: f64) -> f64 {
    if v.is_nan() { f64::NEG_INFINITY } else { v }
}

/// (category, name, count) of the categories present, most populous first (drawn first,
/// so that small parts stay visible on top).
fn category_order(category: &[usize], names: &[String]) -> Vec<(usize, String, usize)> {
    let mut counts = std::collections::BTreeMap::new();
    for &c in category {
        *counts.entry(c).or_insert(0usize) += 1;
    }
    let mut groups: Vec<_> = counts
        .into_iter()
        .map(|(c, count)| {
            let name = names.get(c).cloned().unwrap_or_else(|| format!("part {c}"));
            (c, name, count)
        })
        .collect();
    groups.sort_by_key(|g| std::cmp::Reverse(g.2));
    groups
}

fn colour_range(values: &[f64], range: Option<(f64, f64)>) -> (f64, f64) {
    let (lo, hi) = range.unwrap_or_else(|| span(values.iter().copied(), false));
    canvas::widen(lo, hi, false)
}

fn points_span(points: &[[f64; 2]], k: usize) -> (f64, f64) {
    canvas::pad(span(points.iter().map(|p| p[k]), false), 0.03, false)
}

/// Side of a point's square (px): bigger for few points.
fn square_side(n: usize) -> i32 {
    match n {
        0..=2_000 => 5,
        2_001..=20_000 => 3,
        _ => 2,
    }
}

/// Draws a `side` × `side` pixel square at every finite point inside the plotting area.
fn squares(
    ctx: &MapContext,
    points: impl Iterator<Item = ([f64; 2], RGBColor)>,
    side: i32,
) -> DrawResult {
    let area = ctx.plotting_area();
    let (xs, ys) = area.get_pixel_range();
    let pixels = area.strip_coord_spec();
    let lo = -side / 2;
    for (p, colour) in points {
        if !(p[0].is_finite() && p[1].is_finite()) {
            continue;
        }
        let (x, y) = ctx.backend_coord(&(p[0], p[1]));
        if !(xs.contains(&x) && ys.contains(&y)) {
            continue;
        }
        let (x, y) = (x - xs.start + lo, y - ys.start + lo);
        pixels.draw(&Rectangle::new(
            [(x, y), (x + side - 1, y + side - 1)],
            colour.filled(),
        ))?;
    }
    Ok(())
}

/// What goes right of a map.
enum Strip {
    /// (category, name, count) in drawing order.
    Legend(Vec<(usize, String, usize)>),
    ColourBar((f64, f64), String),
}

impl Strip {
    fn width(&self) -> u32 {
        match self {
            Self::Legend(_) => LEGEND_WIDTH,
            Self::ColourBar(..) => COLOUR_BAR_WIDTH,
        }
    }
}

/// Title, axis labels and data ranges of a map.
struct Frame<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    x: (f64, f64),
    y: (f64, f64),
}

type MapContext<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

const MARGIN: u32 = 12;
const X_LABELS: u32 = 55;
const Y_LABELS: u32 = 80;

/// `x` and `y` extended upwards (the lower ends kept, where a symmetry plane usually
/// lies) so that one unit is as many pixels along both on a `pixels` plotting area.
fn equal_aspect(x: (f64, f64), y: (f64, f64), pixels: (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(pixels.0.max(1)), f64::from(pixels.1.max(1)));
    let x = canvas::widen(x.0, x.1, false);
    let y = canvas::widen(y.0, y.1, false);
    let scale = ((x.1 - x.0) / w).max((y.1 - y.0) / h);
    ((x.0, x.0 + scale * w), (y.0, y.0 + scale * h))
}

/// Height of the title line (px): plotters' ab_glyph text height plus its padding.
const TITLE: u32 = (canvas::TITLE_PX as f64 / 1.24) as u32 + 10;

/// `size` with its height (or width) cut so that data of ranges `x` and `y` at equal
/// aspect ratio leave no empty band, keeping at least 300 px of height and 500 px of
/// width.
fn fit(size: Size, x: (f64, f64), y: (f64, f64), strip_width: u32) -> Size {
    let frame_w = strip_width + 2 * MARGIN + Y_LABELS;
    let frame_h = TITLE + 2 * MARGIN + X_LABELS;
    let (w, h) = (
        size.width.saturating_sub(frame_w).max(1),
        size.height.saturating_sub(frame_h).max(1),
    );
    let x = canvas::widen(x.0, x.1, false);
    let y = canvas::widen(y.0, y.1, false);
    let (sx, sy) = ((x.1 - x.0) / f64::from(w), (y.1 - y.0) / f64::from(h));
    let scale = sx.max(sy);
    let needed = |range: f64| (range / scale).ceil() as u32;
    Size {
        width: (frame_w + needed(x.1 - x.0)).clamp(500.min(size.width), size.width),
        height: (frame_h + needed(y.1 - y.0)).clamp(300.min(size.height), size.height),
    }
}

/// Draws the title, the axes at equal aspect ratio, the data (by `data`, which says
/// whether it drew anything) and the strip.
fn draw_map(
    root: &Area,
    frame: &Frame,
    strip: &Strip,
    data: impl FnOnce(&mut MapContext) -> Result<bool, Box<dyn std::error::Error>>,
) -> DrawResult {
    root.fill(&WHITE)?;
    let area = canvas::titled(root, frame.title)?;
    let (width, height) = area.dim_in_pixel();
    let strip_width = strip.width();
    let (plot, side) = area.split_horizontally(width.saturating_sub(strip_width));
    let pixels = (
        (width.saturating_sub(strip_width + 2 * MARGIN + Y_LABELS)),
        height.saturating_sub(2 * MARGIN + X_LABELS),
    );
    let (x, y) = equal_aspect(frame.x, frame.y, pixels);
    let mut ctx = ChartBuilder::on(&plot)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    ctx.configure_mesh()
        .x_desc(frame.x_label)
        .y_desc(frame.y_label)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(font(16))
        .axis_desc_style(font(18))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    if !data(&mut ctx)? {
        canvas::no_data(&ctx.plotting_area().strip_coord_spec())?;
    }
    match strip {
        Strip::Legend(groups) => {
            let entries: Vec<_> = groups
                .iter()
                .map(|(c, name, count)| (Swatch::Square(palette(*c)), format!("{name} ({count})")))
                .collect();
            canvas::legend(&side, &entries)
        }
        Strip::ColourBar(range, label) => {
            canvas::colour_bar(&side, *range, label, MARGIN, MARGIN + X_LABELS)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::canvas::tests::{png_size, test_dir};

    fn cloud(n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n.max(1) as f64;
                [80.0 * t, 30.0 * (t * 40.0).sin().abs() * t]
            })
            .collect()
    }

    fn view(points: Vec<[f64; 2]>, colouring: Colouring) -> SideView {
        SideView {
            title: "Debris cloud".into(),
            x_label: "z (mm)".into(),
            y_label: "x (mm)".into(),
            points,
            colouring,
            x_range: None,
            y_range: None,
            size: Size::default(),
        }
    }

    #[test]
    fn side_views_by_part_and_by_velocity() {
        let dir = test_dir("side");
        let points = cloud(100_000);
        let n = points.len();
        let by_part = view(
            points.clone(),
            Colouring::Category {
                category: (0..n).map(|i| usize::from(i % 7 == 0)).collect(),
                names: vec!["plate".into()],
            },
        );
        let start = std::time::Instant::now();
        let size = scatter_side_view(&dir.join("part.png"), &by_part).unwrap();
        // 80 mm by 30 mm at equal aspect: full width, the height cut.
        assert_eq!(size.width, 1200);
        assert!(size.height < 800 && size.height >= 300, "{size:?}");
        let by_velocity = view(
            points,
            Colouring::Scalar {
                values: (0..n)
                    .map(|i| {
                        if i % 100 == 0 {
                            f64::NAN
                        } else {
                            i as f64 / n as f64 * 6.0
                        }
                    })
                    .collect(),
                label: "axial velocity (km/s)".into(),
                range: None,
            },
        );
        assert_eq!(
            scatter_side_view(&dir.join("velocity.png"), &by_velocity)
                .unwrap()
                .width,
            1200
        );
        let took = start.elapsed().as_secs_f64();
        assert!(took < 10.0, "two 1e5-point side views took {took:.1} s");
        assert_eq!(png_size(&dir.join("part.png")), (size.width, size.height));
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn odd_side_views() {
        let dir = test_dir("side-odd");
        let path = dir.join("odd.png");
        for points in [
            vec![],
            vec![[1.0, 1.0]],
            vec![[f64::NAN, 0.0], [2.0, 2.0]],
            vec![[3.0, 0.0]; 4],
        ] {
            let n = points.len();
            let size = scatter_side_view(
                &path,
                &view(
                    points.clone(),
                    Colouring::Scalar {
                        values: vec![1.0; n],
                        label: "v".into(),
                        range: Some((2.0, 2.0)),
                    },
                ),
            )
            .unwrap();
            assert_eq!(png_size(&path), (size.width, size.height));
            let size = scatter_side_view(
                &path,
                &view(
                    points,
                    Colouring::Category {
                        category: vec![3; n],
                        names: vec![],
                    },
                ),
            )
            .unwrap();
            assert_eq!(png_size(&path), (size.width, size.height));
        }
        let e = scatter_side_view(
            &path,
            &view(
                cloud(3),
                Colouring::Category {
                    category: vec![0],
                    names: vec![],
                },
            ),
        )
        .unwrap_err();
        assert!(e.to_string().contains("odd.png"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn equal_aspect_keeps_units_square() {
        let (x, y) = equal_aspect((0.0, 100.0), (0.0, 10.0), (1000, 500));
        assert!(((x.1 - x.0) / 1000.0 - (y.1 - y.0) / 500.0).abs() < 1e-12);
        assert_eq!(x, (0.0, 100.0));
        assert_eq!(y, (0.0, 50.0));
    }

    #[test]
    fn fringes_on_quads_and_points() {
        let dir = test_dir("fringe");
        let mut quads = Vec::new();
        let mut values = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                let (x, y) = (i as f64, j as f64);
                quads.push(vec![[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]]);
                values.push((x * x + y * y).sqrt() * 10.0);
            }
        }
        let mut f = Fringe {
            title: "von Mises".into(),
            x_label: "x (mm)".into(),
            y_label: "y (mm)".into(),
            shapes: Shapes::Polygons(quads),
            values,
            label: "von Mises stress (MPa)".into(),
            range: None,
            size: Size {
                width: 800,
                height: 800,
            },
        };
        let size = fringe(&dir.join("quads.png"), &f).unwrap();
        assert_eq!(png_size(&dir.join("quads.png")), (size.width, size.height));
        // A square field in a square image: the plotting area is narrower than high
        // (the colour bar), so the width is kept and the height cut.
        assert_eq!(size.width, 800);
        assert!(size.height < 800, "{size:?}");
        f.shapes = Shapes::Points(cloud(50));
        f.values = vec![f64::NAN; 50];
        fringe(&dir.join("points.png"), &f).unwrap();
        f.shapes = Shapes::Polygons(vec![vec![[0.0, 0.0], [1.0, 1.0]], vec![]]);
        f.values = vec![1.0, 2.0];
        fringe(&dir.join("degenerate.png"), &f).unwrap();
        f.values = vec![1.0];
        assert!(fringe(&dir.join("bad.png"), &f).is_err());
        let _ = std::fs::remove_dir_all(dir);
    }
}
