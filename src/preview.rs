//! `runup check SCENE --preview OUT.png`: a picture of a coast's set-up (the paper's Fig. 1).
//!
//! The DEM as a shaded relief map (hill shading from the north-west, 45° sun; land coloured by
//! height, sea by depth below sea level), the shoreline at sea level, the fluid region (the
//! water columns holding fluid particles, tinted), the wave-maker line with an arrow along its
//! stroke, the domain walls, and the particle counts. Drawn with plotters and the embedded
//! font of `runup_writers::plot`, so it works headless.

use std::path::Path;

use anyhow::{bail, Context, Result};
use plotters::prelude::*;
use runup_dem::Dem;
use runup_state::Kind;
use runup_writers::plot::{register_fonts, FONT};

use runup_scene::Prepared;

/// Pixels along the plot's longer side.
const PLOT_PIXELS: f64 = 900.0;

/// A rendered preview: RGB pixels and where the map sits in them.
pub struct Preview {
    /// RGB bytes, row-major from the top-left pixel.
    pub rgb: Vec<u8>,
    /// Image width \[pixels\].
    pub width: u32,
    /// Image height \[pixels\].
    pub height: u32,
    /// Pixel rectangle of the map: `(left, top, right, bottom)`, right/bottom exclusive.
    pub plot: (i32, i32, i32, i32),
    /// Local extent shown: `(xmin, xmax, ymin, ymax)` \[m\].
    pub extent: (f64, f64, f64, f64),
}

impl Preview {
    /// The pixel that shows local `(x, y)` \[m\].
    pub fn pixel_of(&self, x: f64, y: f64) -> (i32, i32) {
        let (l, t, r, b) = self.plot;
        let (x0, x1, y0, y1) = self.extent;
        let i = l + ((x - x0) / (x1 - x0) * (r - l) as f64).floor() as i32;
        let j = t + ((y1 - y) / (y1 - y0) * (b - t) as f64).floor() as i32;
        (i.clamp(l, r - 1), j.clamp(t, b - 1))
    }

    /// The colour of pixel `(i, j)`.
    pub fn rgb_at(&self, (i, j): (i32, i32)) -> [u8; 3] {
        let k = 3 * (j as usize * self.width as usize + i as usize);
        [self.rgb[k], self.rgb[k + 1], self.rgb[k + 2]]
    }
}

/// Renders the preview of a coast scene.
pub fn render(p: &Prepared) -> Result<Preview> {
    let Some(dem) = &p.dem else {
        bail!("--preview draws a coast's DEM; this scene has no [dem] (a tank)");
    };
    register_fonts();
    let (xmin, xmax, ymin, ymax) = dem.extent();
    let (wx, wy) = (xmax - xmin, ymax - ymin);
    let scale = PLOT_PIXELS / wx.max(wy); // pixels per metre
    let (pw, ph) = (
        ((wx * scale).round() as u32).max(200),
        ((wy * scale).round() as u32).max(200),
    );
    let (left, bottom, top, text) = (90u32, 50u32, 40u32, 100u32);
    // At least 1100 pixels wide, so the text lines below fit.
    let (w, h) = ((pw + left + 40).max(1100), ph + bottom + top + text);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let plot;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let (upper, lower) = root.split_vertically(h - text);
        let mut chart = ChartBuilder::on(&upper)
            .caption(format!("{} — set-up", p.name), (FONT, 18))
            .margin_left(10)
            .margin_right(w as i32 - (pw + left + 10) as i32)
            .x_label_area_size(bottom)
            .y_label_area_size(left)
            .build_cartesian_2d(xmin..xmax, ymin..ymax)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (east) [m]")
            .y_desc("y (north) [m]")
            .label_style((FONT, 12))
            .draw()?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        plot = (px.start, py.start, px.end, py.end);
        let (pw, ph) = ((px.end - px.start) as usize, (py.end - py.start) as usize);
        let image = relief(p, dem, pw, ph, (xmin, xmax, ymin, ymax));
        for j in 0..ph {
            for i in 0..pw {
                let c = image[j * pw + i];
                root.draw_pixel((px.start + i as i32, py.start + j as i32), &c)?;
            }
        }
        overlays(p, &mut chart, (xmin, xmax, ymin, ymax))?;
        let g = &p.generated;
        let sea = p.scene.particles.sea_level;
        let lines =
            [
                format!(
                    "particles: {} fluid, {} boundary, {} piston ({} total); fluid spacing {} m",
                    g.particles.count(Kind::Fluid),
                    g.particles.count(Kind::Boundary),
                    g.particles.count(Kind::Piston),
                    g.particles.len(),
                    g.fluid_spacing
                ),
                format!(
                "sea level z = {sea} m (black line); fluid: cyan tint; wave-maker: red (arrow: \
                 stroke); walls: grey frame{}",
                if p.scene.particles.walls.enabled { "" } else { " (off)" }
            ),
            ];
        let describe = dem.describe();
        let (grid, frame) = describe.rsplit_once("; ").unwrap_or((&describe, ""));
        let lines = [
            lines[0].clone(),
            lines[1].clone(),
            format!("dem: {grid}"),
            format!("     {frame}"),
        ];
        for (k, line) in lines.iter().enumerate() {
            lower.draw_text(
                line,
                &(FONT, 12).into_font().color(&BLACK),
                (10, 8 + 22 * k as i32),
            )?;
        }
        root.present()?;
    }
    Ok(Preview {
        rgb: buf,
        width: w,
        height: h,
        plot,
        extent: (xmin, xmax, ymin, ymax),
    })
}

/// Writes the preview PNG (see [`render`]).
pub fn write(p: &Prepared, path: &Path) -> Result<()> {
    let v = render(p)?;
    image::save_buffer(path, &v.rgb, v.width, v.height, image::ColorType::Rgb8)
        .with_context(|| format!("cannot write the preview {}", path.display()))
}

/// The shaded relief with the sea-level line and the fluid tint, row 0 at the north.
fn relief(
    p: &Prepared,
    dem: &Dem,
    pw: usize,
    ph: usize,
    (xmin, xmax, ymin, ymax): (f64, f64, f64, f64),
) -> Vec<RGBColor> {
    let sea = p.scene.particles.sea_level;
    let (sx, sy) = ((xmax - xmin) / pw as f64, (ymax - ymin) / ph as f64);
    let at = |i: usize, j: usize| (xmin + (i as f64 + 0.5) * sx, ymax - (j as f64 + 0.5) * sy);
    let z: Vec<f64> = (0..ph)
        .flat_map(|j| (0..pw).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (x, y) = at(i, j);
            dem.height_at(x, y).unwrap_or(f64::NAN)
        })
        .collect();
    let (zlo, zhi) = dem.z_range();
    let (deep, high) = ((sea - zlo).max(1e-9), (zhi - sea).max(1e-9));

    // Fluid columns: bins of the fluid spacing holding a fluid particle.
    let dp = p.generated.fluid_spacing;
    let (bx, by) = (
        ((xmax - xmin) / dp).ceil() as usize + 1,
        ((ymax - ymin) / dp).ceil() as usize + 1,
    );
    let mut wet = vec![false; bx * by];
    let st = &p.generated.particles;
    let bin = |x: f64, y: f64| {
        let (i, j) = (((x - xmin) / dp).floor(), ((y - ymin) / dp).floor());
        (i >= 0.0 && j >= 0.0 && (i as usize) < bx && (j as usize) < by)
            .then(|| j as usize * bx + i as usize)
    };
    for k in 0..st.len() {
        if st.kind[k] == Kind::Fluid {
            if let Some(b) = bin(st.pos[k].x, st.pos[k].y) {
                wet[b] = true;
            }
        }
    }

    let mut out = vec![RGBColor(220, 220, 220); pw * ph];
    let zat = |i: usize, j: usize| z[j.min(ph - 1) * pw + i.min(pw - 1)];
    for j in 0..ph {
        for i in 0..pw {
            let v = zat(i, j);
            if v.is_nan() {
                continue;
            }
            // Hill shade: sun from the north-west (azimuth 315°), 45° up.
            let (il, ir) = (i.saturating_sub(1), (i + 1).min(pw - 1));
            let (ju, jd) = (j.saturating_sub(1), (j + 1).min(ph - 1));
            let dzdx = (zat(ir, j) - zat(il, j)) / ((ir - il).max(1) as f64 * sx);
            let dzdy = (zat(i, ju) - zat(i, jd)) / ((jd - ju).max(1) as f64 * sy);
            let n = [-dzdx, -dzdy, 1.0];
            let norm = (n[0] * n[0] + n[1] * n[1] + 1.0).sqrt();
            let sun = [-0.5, 0.5, std::f64::consts::FRAC_1_SQRT_2];
            let shade = ((n[0] * sun[0] + n[1] * sun[1] + n[2] * sun[2]) / norm).max(0.0);
            let shade = if shade.is_nan() { 1.0 } else { shade };
            let base = if v < sea {
                let t = ((sea - v) / deep).clamp(0.0, 1.0);
                lerp([170.0, 215.0, 240.0], [10.0, 50.0, 120.0], t)
            } else {
                let t = ((v - sea) / high).clamp(0.0, 1.0);
                if t < 0.5 {
                    lerp([60.0, 150.0, 60.0], [200.0, 175.0, 120.0], 2.0 * t)
                } else {
                    lerp([200.0, 175.0, 120.0], [250.0, 250.0, 250.0], 2.0 * t - 1.0)
                }
            };
            let f = if v < sea {
                0.75 + 0.35 * shade
            } else {
                0.35 + 0.8 * shade
            };
            let mut c = base.map(|b| b * f);
            let (x, y) = at(i, j);
            if bin(x, y).is_some_and(|b| wet[b]) {
                c = lerp(c, [0.0, 230.0, 255.0], 0.45);
            }
            // The shoreline: sea level crossed towards a neighbour pixel.
            let crosses = [(ir, j), (i, jd)]
                .iter()
                .any(|&(a, b)| (zat(a, b) < sea) != (v < sea) && !zat(a, b).is_nan());
            if crosses {
                c = [0.0, 0.0, 0.0];
            }
            out[j * pw + i] = RGBColor(
                c[0].clamp(0.0, 255.0) as u8,
                c[1].clamp(0.0, 255.0) as u8,
                c[2].clamp(0.0, 255.0) as u8,
            );
        }
    }
    out
}

fn lerp(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [0, 1, 2].map(|k| a[k] + t * (b[k] - a[k]))
}

/// Walls (the domain's frame) and the wave-maker line with its stroke arrow.
fn overlays<DB: DrawingBackend>(
    p: &Prepared,
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    (xmin, xmax, ymin, ymax): (f64, f64, f64, f64),
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    if p.scene.particles.walls.enabled {
        let frame = vec![
            (xmin, ymin),
            (xmax, ymin),
            (xmax, ymax),
            (xmin, ymax),
            (xmin, ymin),
        ];
        chart
            .draw_series(std::iter::once(PathElement::new(
                frame,
                RGBColor(90, 90, 90).stroke_width(5),
            )))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    if let Some(w) = &p.generated.wavemaker {
        let (a, b) = (w.line.start, w.line.end);
        let red = RGBColor(220, 20, 20);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(a[0], a[1]), (b[0], b[1])],
                red.stroke_width(4),
            )))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let len = 0.08 * (xmax - xmin).max(ymax - ymin);
        let m = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0);
        let (nx, ny) = (w.normal.x, w.normal.y);
        let tip = (m.0 + nx * len, m.1 + ny * len);
        let head = 0.3 * len;
        let barbs = [(-nx - ny, -ny + nx), (-nx + ny, -ny - nx)]
            .map(|(dx, dy)| (tip.0 + head * dx * 0.7, tip.1 + head * dy * 0.7));
        for path in [vec![m, tip], vec![barbs[0], tip, barbs[1]]] {
            chart
                .draw_series(std::iter::once(PathElement::new(path, red.stroke_width(3))))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
    }
    Ok(())
}
