//! Line charts (histories, error against wall time) and histograms.

use std::path::Path;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use crate::PlotError;
use crate::canvas::{
    self, Area, DrawResult, LEGEND_WIDTH, Size, Swatch, font, palette, render, span, tick,
};

/// One named line of `(x, y)` points, in the units of the chart's axis labels. A
/// non-finite point (or, on a log axis, a non-positive one) breaks the line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Legend entry of the line.
    pub name: String,
    /// The `(x, y)` points in drawing order.
    pub points: Vec<(f64, f64)>,
}

/// A chart of several series with a legend right of it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LineChart {
    /// Title above the chart.
    pub title: String,
    /// Horizontal axis label, with its unit.
    pub x_label: String,
    /// Vertical axis label, with its unit.
    pub y_label: String,
    /// The lines, each with its own colour and legend entry.
    pub series: Vec<Series>,
    /// Logarithmic horizontal axis (e.g. wall time).
    pub log_x: bool,
    /// Logarithmic vertical axis (e.g. an error).
    pub log_y: bool,
    /// A dot at every point as well as the line (for few points, e.g. a convergence
    /// study).
    pub markers: bool,
    /// Image size; 1200 × 800 px by default.
    pub size: Size,
}

/// Writes `chart` to `path` as a PNG.
pub fn line_chart(path: &Path, chart: &LineChart) -> Result<(), PlotError> {
    render(path, chart.size, |root| {
        root.fill(&WHITE)?;
        draw_line_chart(root, chart)
    })
}

/// Writes `charts` one above the other (each a panel of its own axes) to `path`; the
/// image size is the first chart's width by the sum of their heights (at most 8000 px).
/// No chart gives an image that says "no data".
pub fn stacked_line_charts(path: &Path, charts: &[LineChart]) -> Result<(), PlotError> {
    let size = Size {
        width: charts.first().map_or(1200, |c| c.size.width),
        height: charts
            .iter()
            .map(|c| c.size.height)
            .sum::<u32>()
            .clamp(400, 8000),
    };
    render(path, size, |root| {
        root.fill(&WHITE)?;
        if charts.is_empty() {
            return canvas::no_data(root);
        }
        let panels = root.split_evenly((charts.len(), 1));
        for (panel, chart) in panels.iter().zip(charts) {
            draw_line_chart(panel, chart)?;
        }
        Ok(())
    })
}

/// The runs of consecutive drawable points of `points`.
fn segments(points: &[(f64, f64)], log_x: bool, log_y: bool) -> Vec<Vec<(f64, f64)>> {
    let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
    let mut out = Vec::new();
    let mut run = Vec::new();
    for &(x, y) in points {
        if ok(x, log_x) && ok(y, log_y) {
            run.push((x, y));
        } else if !run.is_empty() {
            out.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        out.push(run);
    }
    out
}

fn draw_line_chart(area: &Area, chart: &LineChart) -> DrawResult {
    let area = canvas::titled(area, &chart.title)?;
    let (width, _) = area.dim_in_pixel();
    let (plot, strip) = area.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
    let points = || chart.series.iter().flat_map(|s| s.points.iter());
    let x = span(points().map(|p| p.0), chart.log_x);
    let y = canvas::pad(span(points().map(|p| p.1), chart.log_y), 0.05, chart.log_y);
    match (chart.log_x, chart.log_y) {
        (false, false) => lines(&plot, chart, x.0..x.1, y.0..y.1)?,
        (true, false) => lines(&plot, chart, (x.0..x.1).log_scale(), y.0..y.1)?,
        (false, true) => lines(&plot, chart, x.0..x.1, (y.0..y.1).log_scale())?,
        (true, true) => lines(&plot, chart, (x.0..x.1).log_scale(), (y.0..y.1).log_scale())?,
    }
    let entries: Vec<_> = chart
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.name.is_empty())
        .map(|(i, s)| (Swatch::Line(palette(i)), s.name.clone()))
        .collect();
    canvas::legend(&strip, &entries)
}

fn lines<X, Y>(area: &Area, chart: &LineChart, x: X, y: Y) -> DrawResult
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut ctx = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(55)
        .y_label_area_size(95)
        .build_cartesian_2d(x, y)?;
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(font(16))
        .axis_desc_style(font(18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let mut drawn = false;
    for (i, s) in chart.series.iter().enumerate() {
        let colour = palette(i);
        for run in segments(&s.points, chart.log_x, chart.log_y) {
            drawn = true;
            if chart.markers || run.len() == 1 {
                ctx.draw_series(run.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
            }
            ctx.draw_series(std::iter::once(PathElement::new(
                run,
                colour.stroke_width(2),
            )))?;
        }
    }
    if !drawn {
        canvas::no_data(&ctx.plotting_area().strip_coord_spec())?;
    }
    Ok(())
}

/// One histogram bar: the weight `value` over `[lo, hi)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bin {
    /// Lower edge of the bar, in the horizontal axis's unit.
    pub lo: f64,
    /// Upper edge of the bar (excluded), in the horizontal axis's unit.
    pub hi: f64,
    /// Height of the bar: the summed weight, in the vertical axis's unit.
    pub value: f64,
}

/// A vertical line across a histogram at `x`, named in the legend.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Position on the horizontal axis, in its unit.
    pub x: f64,
    /// Legend entry of the line.
    pub label: String,
}

/// Bars over a value axis, e.g. debris mass over axial velocity.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Histogram {
    /// Title above the chart.
    pub title: String,
    /// Horizontal axis label, with its unit.
    pub x_label: String,
    /// Vertical axis label, with its unit.
    pub y_label: String,
    /// Bars; a bar with a non-finite edge or value is left out.
    pub bins: Vec<Bin>,
    /// Optional vertical line (e.g. 90 % of the impact speed); none by default.
    pub marker: Option<Marker>,
    /// Image size; 1200 × 800 px by default.
    pub size: Size,
}

/// `count` equal bins over `[lo, hi]` holding the summed weights of `(value, weight)`
/// samples; values outside the range or not finite, and non-finite weights, are left
/// out. No bins for `count == 0` or an empty or non-finite range.
pub fn bin_samples(
    samples: impl IntoIterator<Item = (f64, f64)>,
    count: usize,
    lo: f64,
    hi: f64,
) -> Vec<Bin> {
    if count == 0 || !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let width = (hi - lo) / count as f64;
    let mut bins: Vec<Bin> = (0..count)
        .map(|k| Bin {
            lo: lo + k as f64 * width,
            hi: lo + (k + 1) as f64 * width,
            value: 0.0,
        })
        .collect();
    for (v, w) in samples {
        if v.is_finite() && w.is_finite() && (lo..=hi).contains(&v) {
            let k = (((v - lo) / width) as usize).min(count - 1);
            bins[k].value += w;
        }
    }
    bins
}

/// Writes `h` to `path` as a PNG.
pub fn histogram(path: &Path, h: &Histogram) -> Result<(), PlotError> {
    let bins: Vec<&Bin> = h
        .bins
        .iter()
        .filter(|b| b.lo.is_finite() && b.hi.is_finite() && b.value.is_finite())
        .collect();
    render(path, h.size, |root| {
        root.fill(&WHITE)?;
        let area = canvas::titled(root, &h.title)?;
        let marker = h.marker.as_ref().filter(|m| m.x.is_finite());
        let x = span(
            bins.iter()
                .flat_map(|b| [b.lo, b.hi])
                .chain(marker.map(|m| m.x)),
            false,
        );
        let top = span(bins.iter().map(|b| b.value).chain([0.0]), false).1;
        let y = (span([0.0, top], false).0.min(0.0), top * 1.08);
        let mut ctx = ChartBuilder::on(&area)
            .margin(12)
            .margin_right(30)
            .x_label_area_size(55)
            .y_label_area_size(95)
            .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
        ctx.configure_mesh()
            .x_desc(h.x_label.as_str())
            .y_desc(h.y_label.as_str())
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(font(16))
            .axis_desc_style(font(18))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let fill = palette(0);
        ctx.draw_series(
            bins.iter()
                .map(|b| Rectangle::new([(b.lo, 0.0), (b.hi, b.value)], fill.mix(0.8).filled())),
        )?;
        ctx.draw_series(
            bins.iter()
                .filter(|b| b.value != 0.0)
                .map(|b| Rectangle::new([(b.lo, 0.0), (b.hi, b.value)], fill.stroke_width(1))),
        )?;
        if let Some(m) = marker {
            let red = palette(3);
            ctx.draw_series(std::iter::once(PathElement::new(
                vec![(m.x, y.0), (m.x, y.1)],
                red.stroke_width(2),
            )))?
            .label(m.label.as_str())
            .legend(move |(px, py)| {
                PathElement::new(vec![(px, py), (px + 24, py)], red.stroke_width(2))
            });
            ctx.configure_series_labels()
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(font(16))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        if bins.iter().all(|b| b.value == 0.0) {
            canvas::no_data(&ctx.plotting_area().strip_coord_spec())?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::canvas::tests::{png_size, test_dir};

    fn chart(series: Vec<Series>) -> LineChart {
        LineChart {
            title: "Energy history".into(),
            x_label: "time (µs)".into(),
            y_label: "energy (J)".into(),
            series,
            ..Default::default()
        }
    }

    #[test]
    fn line_chart_writes_a_png_of_the_size_asked() {
        let dir = test_dir("line");
        let path = dir.join("energy.png");
        let mut c = chart(vec![
            Series {
                name: "kinetic".into(),
                points: (0..100).map(|i| (i as f64, 100.0 - i as f64)).collect(),
            },
            Series {
                name: "internal".into(),
                points: (0..100).map(|i| (i as f64, i as f64)).collect(),
            },
        ]);
        c.size = Size {
            width: 900,
            height: 500,
        };
        line_chart(&path, &c).unwrap();
        assert_eq!(png_size(&path), (900, 500));
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn odd_series_give_plots_not_panics() {
        let dir = test_dir("line-odd");
        let cases = [
            vec![],
            vec![Series::default()],
            vec![Series {
                name: "one".into(),
                points: vec![(1.0, 2.0)],
            }],
            vec![Series {
                name: "flat and NaN".into(),
                points: vec![
                    (0.0, 3.0),
                    (f64::NAN, 3.0),
                    (1.0, 3.0),
                    (2.0, f64::INFINITY),
                ],
            }],
            vec![Series {
                name: "all NaN".into(),
                points: vec![(f64::NAN, f64::NAN); 3],
            }],
        ];
        for (k, series) in cases.into_iter().enumerate() {
            for (log_x, log_y) in [(false, false), (true, true)] {
                let path = dir.join(format!("odd{k}-{log_x}.png"));
                let mut c = chart(series.clone());
                c.log_x = log_x;
                c.log_y = log_y;
                c.markers = log_x;
                line_chart(&path, &c).unwrap();
                assert_eq!(png_size(&path), (1200, 800));
            }
        }
        let path = dir.join("stacked.png");
        stacked_line_charts(&path, &[chart(vec![]), chart(vec![])]).unwrap();
        assert_eq!(png_size(&path), (1200, 1600));
        stacked_line_charts(&path, &[]).unwrap();
        assert_eq!(png_size(&path), (1200, 400));
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn error_against_wall_time_on_log_axes() {
        let dir = test_dir("line-log");
        let path = dir.join("pareto.png");
        let mut c = chart(vec![Series {
            name: "SPH".into(),
            points: vec![(12.0, 8.0), (150.0, 3.1), (1015.0, 0.6), (-1.0, 1.0)],
        }]);
        c.log_x = true;
        c.log_y = true;
        c.markers = true;
        line_chart(&path, &c).unwrap();
        assert_eq!(png_size(&path), (1200, 800));
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn samples_fall_into_bins() {
        let bins = bin_samples(
            [
                (0.5, 1.0),
                (1.5, 2.0),
                (2.0, 4.0),
                (5.0, 8.0),
                (f64::NAN, 1.0),
            ],
            2,
            0.0,
            2.0,
        );
        assert_eq!(bins.len(), 2);
        assert_eq!(bins[0].value, 1.0);
        assert_eq!(bins[1].value, 6.0);
        assert_eq!(bins[1].hi, 2.0);
        assert!(bin_samples([(1.0, 1.0)], 4, 1.0, 1.0).is_empty());
        assert!(bin_samples([(1.0, 1.0)], 0, 0.0, 1.0).is_empty());
    }

    #[test]
    fn histogram_with_marker_and_odd_bins() {
        let dir = test_dir("hist");
        let path = dir.join("mass_velocity.png");
        let mut h = Histogram {
            title: "Debris".into(),
            x_label: "axial velocity (km/s)".into(),
            y_label: "mass (g)".into(),
            bins: bin_samples((0..1000).map(|i| (i as f64 * 0.006, 0.001)), 50, 0.0, 6.5),
            marker: Some(Marker {
                x: 5.35,
                label: "90 % of impact speed".into(),
            }),
            ..Default::default()
        };
        histogram(&path, &h).unwrap();
        assert_eq!(png_size(&path), (1200, 800));
        h.bins = vec![];
        histogram(&path, &h).unwrap();
        h.bins = vec![Bin {
            lo: f64::NAN,
            hi: 1.0,
            value: 2.0,
        }];
        h.marker = Some(Marker {
            x: f64::NAN,
            label: "none".into(),
        });
        histogram(&path, &h).unwrap();
        h.bins = vec![Bin {
            lo: 1.0,
            hi: 1.0,
            value: 0.0,
        }];
        histogram(&path, &h).unwrap();
        assert_eq!(png_size(&path), (1200, 800));
        let _ = std::fs::remove_dir_all(dir);
    }
}
