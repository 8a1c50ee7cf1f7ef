//! What every plot shares: the image buffer and its PNG encoding, the embedded font,
//! axis ranges that survive odd data, tick labels, colours, the legend strip and the
//! colour bar.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::PlotError;

/// The embedded DejaVu Sans (licence in `fonts/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Font family every text of the crate uses (registered from [`FONT`]).
pub(crate) const FAMILY: &str = "sans-serif";

pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Image size in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    /// Width (px), 200 to 8000.
    pub width: u32,
    /// Height (px), 150 to 8000.
    pub height: u32,
}

impl Default for Size {
    /// 1200 × 800 px.
    fn default() -> Self {
        Self {
            width: 1200,
            height: 800,
        }
    }
}

/// Registers the embedded font once; `false` if it does not load.
fn font_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok())
}

/// Draws with `draw` on a white `size` image and writes it to `path` as an RGB PNG.
pub(crate) fn render(
    path: &Path,
    size: Size,
    draw: impl FnOnce(&Area) -> DrawResult,
) -> Result<(), PlotError> {
    let Size { width, height } = size;
    if !(200..=8000).contains(&width) || !(150..=8000).contains(&height) {
        return Err(PlotError::invalid(
            path,
            format!("image size {width} × {height} px is outside 200–8000 × 150–8000"),
        ));
    }
    let failed = |message: String| PlotError::Draw {
        path: path.to_owned(),
        message,
    };
    if !font_ready() {
        return Err(failed("the embedded font does not load".into()));
    }
    let mut buffer = vec![255u8; 3 * width as usize * height as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        draw(&root).map_err(|e| failed(e.to_string()))?;
        root.present().map_err(|e| failed(e.to_string()))?;
    }
    let file = File::create(path).map_err(|e| PlotError::io(path, e))?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .write_header()
        .and_then(|mut w| w.write_image_data(&buffer))
        .map_err(|e| failed(format!("PNG encoding: {e}")))
}

/// A text style of the embedded font, `px` pixels high.
pub(crate) fn font(px: u32) -> TextStyle<'static> {
    (FAMILY, px).into_font().color(&BLACK)
}

/// Pixel size of titles.
pub(crate) const TITLE_PX: u32 = 24;

/// The area below a title line of `title`.
pub(crate) fn titled<'a>(
    area: &Area<'a>,
    title: &str,
) -> Result<Area<'a>, Box<dyn std::error::Error>> {
    Ok(area.titled(title, font(TITLE_PX))?)
}

/// The finite range of `values` (only positive ones for a log axis), widened when it is
/// empty or of zero width, so that an axis can always be built from it.
pub(crate) fn span(values: impl IntoIterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() && (!log || v > 0.0) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    widen(lo, hi, log)
}

/// `(lo, hi)` made usable as an axis range: a fallback when empty or not finite, a
/// margin around a single value.
pub(crate) fn widen(lo: f64, hi: f64, log: bool) -> (f64, f64) {
    if log {
        if !(lo > 0.0 && hi >= lo && hi.is_finite()) {
            return (1.0, 10.0);
        }
        return if hi > lo * 1.000_001 {
            (lo, hi)
        } else {
            (lo / 2.0, hi * 2.0)
        };
    }
    if !(lo.is_finite() && hi.is_finite() && hi >= lo) {
        return (0.0, 1.0);
    }
    let width = hi - lo;
    let scale = lo.abs().max(hi.abs());
    let range = if width > 1e-12 * scale && width.is_finite() {
        (lo, hi)
    } else if scale > 0.0 {
        (lo - 0.05 * scale, hi + 0.05 * scale)
    } else {
        (-0.5, 0.5)
    };
    if range.0.is_finite() && range.1.is_finite() {
        range
    } else {
        (0.0, 1.0)
    }
}

/// `(lo, hi)` with a margin of `fraction` of its width on each side.
pub(crate) fn pad((lo, hi): (f64, f64), fraction: f64, log: bool) -> (f64, f64) {
    if log {
        let f = (hi / lo).powf(fraction);
        return (lo / f, hi * f);
    }
    let m = fraction * (hi - lo);
    let padded = (lo - m, hi + m);
    if padded.0.is_finite() && padded.1.is_finite() {
        padded
    } else {
        (lo, hi)
    }
}

/// A tick label: plain for ordinary magnitudes, scientific for very large or small.
pub(crate) fn tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" { "0".into() } else { s.into() }
    }
}

/// Distinct colours for series and categories (Tableau 10, then six darker ones),
/// repeating after sixteen.
pub(crate) fn palette(i: usize) -> RGBColor {
    const COLOURS: [RGBColor; 16] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
        RGBColor(0, 0, 0),
        RGBColor(0, 0, 128),
        RGBColor(128, 0, 0),
        RGBColor(0, 100, 100),
        RGBColor(110, 110, 0),
        RGBColor(90, 0, 120),
    ];
    COLOURS[i % COLOURS.len()]
}

/// The colour of `v` on the colour map over `(lo, hi)` (clamped); grey for NaN.
pub(crate) fn colour_of(v: f64, (lo, hi): (f64, f64)) -> RGBColor {
    if !v.is_finite() {
        return RGBColor(190, 190, 190);
    }
    // Viridis at nine evenly spaced stops, linearly interpolated.
    const STOPS: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let h = ((v - lo) / (hi - lo)).clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let k = (h.floor() as usize).min(STOPS.len() - 2);
    let f = h - k as f64;
    let c = |j: usize| (STOPS[k][j] + f * (STOPS[k + 1][j] - STOPS[k][j])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// One legend entry: a swatch drawn at a pixel position, then the text.
pub(crate) enum Swatch {
    Line(RGBColor),
    Square(RGBColor),
}

/// Width of the legend strip right of a chart (px).
pub(crate) const LEGEND_WIDTH: u32 = 240;

/// Draws `entries` one below the other in `area` (a strip right of the chart).
pub(crate) fn legend(area: &Area, entries: &[(Swatch, String)]) -> DrawResult {
    let style = font(16);
    let (_, height) = area.dim_in_pixel();
    let mut y = 40;
    for (i, (swatch, text)) in entries.iter().enumerate() {
        let lines = legend_lines(text);
        if y + 12 + 20 * (lines.len() as i32 - 1) > height as i32 {
            area.draw_text(
                &format!("… {} more", entries.len() - i),
                &style,
                (12, y - 8),
            )?;
            break;
        }
        match swatch {
            Swatch::Line(c) => {
                area.draw(&PathElement::new(vec![(10, y), (40, y)], c.stroke_width(3)))?
            }
            Swatch::Square(c) => {
                area.draw(&Rectangle::new([(18, y - 7), (32, y + 7)], c.filled()))?
            }
        }
        for (k, line) in lines.iter().enumerate() {
            area.draw_text(line, &style, (48, y - 8 + 20 * k as i32))?;
        }
        y += 24 + 20 * (lines.len() as i32 - 1);
    }
    Ok(())
}

/// Characters of a legend line that fit the strip.
const LEGEND_LINE_CHARS: usize = 24;

/// A legend entry on at most two lines of [`LEGEND_LINE_CHARS`], broken after the last
/// `_` or space that fits (metric names such as `debris_cloud_front_velocity_km_s`), the
/// rest cut.
fn legend_lines(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.chars().collect();
    if chars.len() <= LEGEND_LINE_CHARS {
        return vec![text.to_owned()];
    }
    let head = &chars[..LEGEND_LINE_CHARS];
    let cut = head
        .iter()
        .rposition(|&c| c == '_' || c == ' ')
        .map_or(LEGEND_LINE_CHARS, |k| k + 1);
    let first: String = chars[..cut].iter().collect();
    let second: String = chars[cut..].iter().take(LEGEND_LINE_CHARS).collect();
    vec![first, second]
}

/// Width of the colour-bar strip right of a chart (px).
pub(crate) const COLOUR_BAR_WIDTH: u32 = 150;

/// A vertical colour bar over `range` with `label` along it, filling `area`; `top` and
/// `bottom` are the pixel margins that line it up with the chart beside it.
pub(crate) fn colour_bar(
    area: &Area,
    range: (f64, f64),
    label: &str,
    top: u32,
    bottom: u32,
) -> DrawResult {
    let mut bar = ChartBuilder::on(area)
        .margin_top(top)
        .margin_bottom(bottom)
        .margin_left(10)
        .margin_right(10)
        .right_y_label_area_size(90)
        .build_cartesian_2d(0.0..1.0, range.0..range.1)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_formatter(&tick)
        .label_style(font(15))
        .axis_desc_style(font(17))
        .draw()?;
    const STEPS: usize = 128;
    let step = (range.1 - range.0) / STEPS as f64;
    bar.draw_series((0..STEPS).map(|k| {
        let v = range.0 + (k as f64 + 0.5) * step;
        Rectangle::new(
            [
                (0.0, range.0 + k as f64 * step),
                (1.0, range.0 + (k + 1) as f64 * step),
            ],
            colour_of(v, range).filled(),
        )
    }))?;
    bar.draw_series(std::iter::once(Rectangle::new(
        [(0.0, range.0), (1.0, range.1)],
        BLACK.stroke_width(1),
    )))?;
    Ok(())
}

/// Writes "no data" in the middle of `area`.
pub(crate) fn no_data(area: &Area) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    area.draw_text(
        "no data",
        &font(22).color(&RGBColor(120, 120, 120)),
        (w as i32 / 2 - 40, h as i32 / 2 - 11),
    )?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn long_legend_entries_break_after_an_underscore() {
        assert_eq!(legend_lines("kinetic"), ["kinetic"]);
        assert_eq!(
            legend_lines("debris_cloud_front_velocity_km_s"),
            ["debris_cloud_front_", "velocity_km_s"]
        );
        assert_eq!(
            legend_lines("rear_wall_hole_diameter_mm"),
            ["rear_wall_hole_diameter_", "mm"]
        );
        let unbroken = "x".repeat(60);
        assert_eq!(legend_lines(&unbroken), ["x".repeat(24), "x".repeat(24)]);
    }

    /// Width and height from a PNG's signature and IHDR chunk, or a description of what
    /// is wrong.
    pub(crate) fn png_size(path: &Path) -> (u32, u32) {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(bytes.len() > 33, "{} is too short", path.display());
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR", "first chunk is IHDR");
        let be =
            |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        (be(16), be(20))
    }

    /// A fresh folder under the system temporary folder.
    pub(crate) fn test_dir(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("hvi-plot-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn spans_survive_odd_data() {
        assert_eq!(span([], false), (0.0, 1.0));
        assert_eq!(span([f64::NAN, f64::INFINITY], false), (0.0, 1.0));
        assert_eq!(span([0.0, 0.0], false), (-0.5, 0.5));
        let (lo, hi) = span([2.0], false);
        assert!(lo < 2.0 && hi > 2.0);
        assert_eq!(span([-1.0, 0.0], true), (1.0, 10.0));
        assert_eq!(span([1.0, 100.0, -3.0], true), (1.0, 100.0));
        let (lo, hi) = span([f64::MAX, -f64::MAX], false);
        assert!(lo.is_finite() && hi.is_finite() && hi > lo);
    }

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(&0.0), "0");
        assert_eq!(tick(&2.5), "2.5");
        assert_eq!(tick(&1200.0), "1200");
        assert_eq!(tick(&1.5e-6), "1.50e-6");
        assert_eq!(tick(&-0.00001), "-1.00e-5");
    }

    #[test]
    fn bad_size_is_an_error_naming_the_file() {
        let dir = test_dir("size");
        let path = dir.join("tiny.png");
        let e = render(
            &path,
            Size {
                width: 10,
                height: 10,
            },
            |_| Ok(()),
        )
        .unwrap_err();
        assert!(e.to_string().contains("tiny.png"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
