//! PNG figures without a display or system fonts: plotters' bitmap backend with an embedded
//! font (DejaVu Sans Mono, Bitstream Vera licence, `fonts/DejaVu-LICENSE.txt`).
//!
//! Call [`register_fonts`] (idempotent) before drawing text, or use [`line_chart`], which does.
//! Every figure names the font family [`FONT`].

use crate::WriteError;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// Font family name registered by [`register_fonts`].
pub const FONT: &str = "sans-serif";

static FONT_BYTES: &[u8] = include_bytes!("../fonts/DejaVuSansMono.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded font under [`FONT`] for every style plotters asks for.
pub fn register_fonts() {
    REGISTER.call_once(|| {
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            // The embedded file is a valid TrueType font; a failure here is a build defect.
            if plotters::style::register_font(FONT, style, FONT_BYTES).is_err() {
                panic!("the embedded DejaVu font does not parse");
            }
        }
    });
}

/// A short tick label: up to 4 significant digits, exponent form for very large or small
/// magnitudes.
fn tick(v: f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        // Zero up to rounding of the tick positions.
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

/// One line of a [`line_chart`].
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, y) points in order.
    pub points: Vec<(f64, f64)>,
}

/// Writes a PNG line chart (`width`×`height` pixels) of `series` with axis labels and a
/// legend. Non-finite points are skipped. Ranges are fitted to the data with a 5% margin.
pub fn line_chart(
    path: &Path,
    size: (u32, u32),
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), WriteError> {
    line_chart_marked(path, size, title, x_label, y_label, series, &[])
}

/// [`line_chart`] with `marks` drawn as rings over the lines: each `(k, points)` in the colour
/// of `series[k]` (reference values over the simulated curves). Ranges fit both.
pub fn line_chart_marked(
    path: &Path,
    (width, height): (u32, u32),
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    marks: &[(usize, Series)],
) -> Result<(), WriteError> {
    register_fonts();
    let err = |e: String| WriteError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    };
    let finite = || {
        series
            .iter()
            .chain(marks.iter().map(|(_, s)| s))
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
    };
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in finite() {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a {
            0.05 * (b - a)
        } else {
            0.5 * a.abs().max(1.0)
        };
        (a - d, b + d)
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1), pad(y0, y1));
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .y_label_formatter(&|v| tick(*v))
        .x_label_formatter(&|v| tick(*v))
        .label_style((FONT, 13))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, s) in series.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    for (k, s) in marks {
        let color = Palette99::pick(*k).to_rgba();
        let pts = s
            .points
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        chart
            .draw_series(pts.map(|&p| Circle::new(p, 6, color.stroke_width(3))))
            .map_err(|e| err(e.to_string()))?
            .label(s.label.clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 13))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// How a [`Layer`] of a [`log_log_chart`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// Filled circles at the points.
    Dots,
    /// Hollow rings, larger: to circle points drawn by another layer (e.g. a Pareto front).
    Rings,
    /// A line through the points, in order.
    Line,
    /// A dashed-looking thin line through the points (a fit).
    ThinLine,
}

/// One layer of a [`log_log_chart`].
#[derive(Debug, Clone)]
pub struct Layer {
    /// Legend label (empty: no legend entry).
    pub label: String,
    /// (x, y) points; those not finite and positive are skipped.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
    /// Palette index of its colour (layers sharing an index share a colour).
    pub colour: usize,
}

/// Writes a PNG chart with logarithmic x and y axes (`width`×`height` pixels) of `layers`,
/// with axis labels and a legend (upper right); ranges fit the positive finite points with a
/// margin, and room above them for the legend.
pub fn log_log_chart(
    path: &Path,
    (width, height): (u32, u32),
    title: &str,
    x_label: &str,
    y_label: &str,
    layers: &[Layer],
) -> Result<(), WriteError> {
    register_fonts();
    let err = |e: String| WriteError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    };
    let ok = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0;
    // Drawn in log10 coordinates on linear axes, labelled with the values (plotters' own log
    // axes label only some decades of a short range).
    let log = |&(x, y): &(f64, f64)| (x.log10(), y.log10());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in layers
        .iter()
        .flat_map(|l| l.points.iter())
        .filter(|p| ok(p))
        .map(log)
    {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    // A tenth of the span (at least 0.05 decade) each side; on y, half the span more on top
    // to keep the legend (upper right) off the points.
    let pad = |a: f64, b: f64, top: f64| {
        let span = (b - a).max(0.5);
        (a - 0.1 * span, b + (0.1 + top) * span)
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1, 0.0), pad(y0, y1, 0.5));
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(e.to_string()))?;
    let value = |v: &f64| {
        let x = 10f64.powf(*v);
        let digits = 2 - x.log10().floor() as i32;
        if (0..=8).contains(&digits) {
            // Three significant digits, trailing zeros dropped.
            let s = format!("{x:.*}", digits as usize);
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.')
            } else {
                &s
            };
            s.to_string()
        } else {
            tick(x)
        }
    };
    chart
        .configure_mesh()
        .x_labels(8)
        .y_labels(8)
        .x_desc(format!("{x_label} (log scale)"))
        .y_desc(format!("{y_label} (log scale)"))
        .y_label_formatter(&value)
        .x_label_formatter(&value)
        .label_style((FONT, 13))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for l in layers {
        let color = Palette99::pick(l.colour).to_rgba();
        let pts: Vec<(f64, f64)> = l.points.iter().filter(|p| ok(p)).map(log).collect();
        let drawn = match l.mark {
            Mark::Dots => chart.draw_series(
                pts.iter()
                    .map(|&p| Circle::new(p, 5, color.filled()))
                    .collect::<Vec<_>>(),
            ),
            Mark::Rings => chart.draw_series(
                pts.iter()
                    .map(|&p| Circle::new(p, 9, color.stroke_width(2)))
                    .collect::<Vec<_>>(),
            ),
            Mark::Line => chart.draw_series(LineSeries::new(pts, color.stroke_width(2))),
            Mark::ThinLine => chart.draw_series(LineSeries::new(pts, color.stroke_width(1))),
        }
        .map_err(|e| err(e.to_string()))?;
        if !l.label.is_empty() {
            let mark = l.mark;
            drawn.label(l.label.clone()).legend(move |(x, y)| {
                let e: DynElement<'static, BitMapBackend, (i32, i32)> = match mark {
                    Mark::Dots => Circle::new((x + 10, y), 5, color.filled()).into_dyn(),
                    Mark::Rings => Circle::new((x + 10, y), 7, color.stroke_width(2)).into_dyn(),
                    Mark::Line | Mark::ThinLine => {
                        PathElement::new(vec![(x, y), (x + 20, y)], color).into_dyn()
                    }
                };
                e
            });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 12))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// A regular grid of values for [`heat_map`]: `ncols × nrows` cells, row-major from the south
/// row, cell (0, 0) with its lower-left corner at `corner`. NaN cells are drawn sand where
/// `land` is true (dry land) and pale blue where it is false (sea); grey without a mask.
#[derive(Debug, Clone)]
pub struct HeatGrid<'a> {
    /// Cell columns.
    pub ncols: usize,
    /// Cell rows.
    pub nrows: usize,
    /// Cell size in axis units.
    pub cell: f64,
    /// Lower-left corner of the grid in axis units.
    pub corner: (f64, f64),
    /// The values.
    pub values: &'a [f64],
    /// Which cells are land, for the colour of NaN cells.
    pub land: Option<&'a [bool]>,
}

/// Viridis-like colour of `t` ∈ [0, 1].
fn colour(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Writes a PNG heat map (`width`×`height` pixels) of `raster` with axes, a colour bar
/// labelled `value_label`, and NaN cells in light grey. The colour range is the finite values'
/// range (or [0, 1] if there are none).
pub fn heat_map(
    path: &Path,
    (width, height): (u32, u32),
    title: &str,
    (x_label, y_label): (&str, &str),
    value_label: &str,
    raster: &HeatGrid<'_>,
) -> Result<(), WriteError> {
    register_fonts();
    let err = |e: String| WriteError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in raster.values.iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        (lo, hi) = (0.0, 1.0);
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    let (x0, y0) = raster.corner;
    let (x1, y1) = (
        x0 + raster.ncols as f64 * raster.cell,
        y0 + raster.nrows as f64 * raster.cell,
    );
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (map_area, bar_area) = root.split_horizontally(width.saturating_sub(110));
    let mut chart = ChartBuilder::on(&map_area)
        .caption(title, (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 13))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let grey = RGBColor(215, 215, 215);
    let sand = RGBColor(236, 224, 200);
    let sea = RGBColor(205, 225, 245);
    let cells = (0..raster.nrows).flat_map(|r| (0..raster.ncols).map(move |c| (c, r)));
    chart
        .draw_series(cells.map(|(c, r)| {
            let k = r * raster.ncols + c;
            let v = raster.values[k];
            let fill = match (v.is_finite(), raster.land.map(|l| l[k])) {
                (true, _) => colour((v - lo) / (hi - lo)),
                (false, Some(true)) => sand,
                (false, Some(false)) => sea,
                (false, None) => grey,
            };
            let (cx, cy) = (x0 + c as f64 * raster.cell, y0 + r as f64 * raster.cell);
            Rectangle::new(
                [(cx, cy), (cx + raster.cell, cy + raster.cell)],
                fill.filled(),
            )
        }))
        .map_err(|e| err(e.to_string()))?;
    let mut bar = ChartBuilder::on(&bar_area)
        .margin_top(44)
        .margin_bottom(52)
        .margin_right(8)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| err(e.to_string()))?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(value_label)
        .label_style((FONT, 12))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let steps = 100;
    bar.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colour((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Width and height of a PNG file from its IHDR chunk, or None if it is not a PNG.
pub fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    if bytes.len() < 24 || &bytes[..8] != b"\x89PNG\r\n\x1a\n" || &bytes[12..16] != b"IHDR" {
        return None;
    }
    let w = u32::from_be_bytes(bytes[16..20].try_into().ok()?);
    let h = u32::from_be_bytes(bytes[20..24].try_into().ok()?);
    Some((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_chart_writes_a_png_of_the_asked_size() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sine.png");
        let pts = (0..100)
            .map(|i| {
                let x = i as f64 * 0.1;
                (x, x.sin())
            })
            .collect();
        line_chart(
            &path,
            (640, 400),
            "sine",
            "x [rad]",
            "sin x",
            &[Series {
                label: "sin".into(),
                points: pts,
            }],
        )
        .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        // IHDR: width and height, big-endian, at bytes 16..24.
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), (640, 400));
        // Not blank: the drawn image is not a single colour (PNG of pure white compresses to
        // a few hundred bytes).
        assert!(
            bytes.len() > 5000,
            "PNG has content ({} bytes)",
            bytes.len()
        );
    }

    #[test]
    fn heat_map_writes_a_png_of_the_asked_size() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.png");
        let values: Vec<f64> = (0..40 * 30)
            .map(|k| {
                if k % 7 == 0 {
                    f64::NAN
                } else {
                    (k % 40) as f64
                }
            })
            .collect();
        let raster = HeatGrid {
            ncols: 40,
            nrows: 30,
            cell: 10.0,
            corner: (1000.0, 2000.0),
            values: &values,
            land: None,
        };
        heat_map(&path, (700, 500), "test", ("x [m]", "y [m]"), "v", &raster).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(png_size(&bytes), Some((700, 500)));
        assert!(
            bytes.len() > 5000,
            "PNG has content ({} bytes)",
            bytes.len()
        );
        assert_eq!(png_size(b"not a png at all, no header here"), None);
    }

    #[test]
    fn log_log_chart_writes_a_png_of_the_asked_size() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("loglog.png");
        let pts: Vec<(f64, f64)> = (1..8).map(|k| (k as f64, 0.3 / k as f64)).collect();
        let layers = [
            Layer {
                label: "runs".into(),
                points: pts.clone(),
                mark: Mark::Dots,
                colour: 0,
            },
            Layer {
                label: "front".into(),
                points: pts[..3].to_vec(),
                mark: Mark::Rings,
                colour: 1,
            },
            Layer {
                label: "fit".into(),
                points: vec![(1.0, 0.3), (7.0, 0.3 / 7.0), (f64::NAN, 1.0), (0.0, 1.0)],
                mark: Mark::ThinLine,
                colour: 2,
            },
        ];
        log_log_chart(&path, (640, 420), "t", "x", "y", &layers).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(png_size(&bytes), Some((640, 420)));
        assert!(
            bytes.len() > 5000,
            "PNG has content ({} bytes)",
            bytes.len()
        );
    }
}
