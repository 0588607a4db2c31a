//! Snapshots of a run like the paper's Fig. 2 and 3: the fluid particles over the shaded
//! terrain, seen from a named view or a camera angle, drawn with a depth buffer into a PNG
//! (plotters' bitmap backend and embedded font, as the other figures).
//!
//! The projection is orthographic: the camera looks along `azimuth` (degrees clockwise from
//! north) tilted `elevation` degrees below the horizon (90: straight down, north up). The
//! terrain's triangles are lit by a fixed sun in the north-west; each fluid particle is a
//! disc 1.4 spacings wide, coloured by speed, hidden where terrain is in front of it; boundary
//! particles (a tank's walls, the paddle) are drawn under the fluid.

use crate::plot::{register_fonts, FONT};
use crate::WriteError;
use plotters::prelude::*;
use std::path::Path;

/// A camera direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Direction the camera looks, degrees clockwise from north (+y).
    pub azimuth: f64,
    /// Degrees below the horizon, in (0, 90].
    pub elevation: f64,
    /// Name for titles and file names.
    pub name: &'static str,
}

impl View {
    /// `front` (from the sea, looking north, 30° down), `back` (from inland, looking south),
    /// `top` (straight down, north up) or `AZ,EL` in degrees.
    pub fn parse(s: &str) -> Result<Self, String> {
        let named = |azimuth, elevation, name| Self {
            azimuth,
            elevation,
            name,
        };
        match s {
            "front" => return Ok(named(0.0, 30.0, "front")),
            "back" => return Ok(named(180.0, 30.0, "back")),
            "top" => return Ok(named(0.0, 90.0, "top")),
            _ => {}
        }
        let bad = || {
            format!(
                "--view {s:?}: give front, back, top or AZIMUTH,ELEVATION in degrees (azimuth \
                 clockwise from north, elevation in (0, 90])"
            )
        };
        let (a, e) = s.split_once(',').ok_or_else(bad)?;
        let (a, e): (f64, f64) = (
            a.trim().parse().map_err(|_| bad())?,
            e.trim().parse().map_err(|_| bad())?,
        );
        if !(a.is_finite() && e > 0.0 && e <= 90.0) {
            return Err(bad());
        }
        Ok(named(a, e, "camera"))
    }

    /// (right, up, forward) unit vectors of the camera.
    fn basis(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let (a, e) = (self.azimuth.to_radians(), self.elevation.to_radians());
        let f = [a.sin() * e.cos(), a.cos() * e.cos(), -e.sin()];
        let r = [a.cos(), -a.sin(), 0.0];
        let u = cross(r, f);
        (r, u, f)
    }
}

/// The terrain as triangles with per-vertex colours (RGB in [0, 1]), local metres.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Surface {
    /// Vertices.
    pub points: Vec<[f64; 3]>,
    /// Per-vertex colours.
    pub colors: Vec<[f64; 3]>,
    /// Three vertex indices per triangle.
    pub indices: Vec<u32>,
}

/// One snapshot's content.
#[derive(Debug, Clone)]
pub struct Snapshot<'a> {
    /// The terrain.
    pub surface: &'a Surface,
    /// Fluid positions, local metres.
    pub points: &'a [[f32; 3]],
    /// Boundary particles drawn as grey discs (a tank, which has no terrain mesh).
    pub boundary: &'a [[f32; 3]],
    /// Speed per point in m/s (colour), or empty for one colour.
    pub speed: &'a [f32],
    /// The fluid spacing in m (a disc is 1.4 of it wide).
    pub spacing: f64,
    /// Speed at the top of the colour scale in m/s.
    pub speed_max: f64,
    /// Title line.
    pub title: String,
}

impl Surface {
    /// The terrain mesh of a `/terrain` message (a `foxglove.SceneUpdate` with one triangle
    /// list, as runup writes it).
    pub fn from_scene_update(data: &[u8]) -> Result<Self, String> {
        use foxglove::Decode;
        let u = foxglove::messages::SceneUpdate::decode(data)
            .map_err(|e| format!("/terrain does not decode: {e}"))?;
        let tri = u
            .entities
            .iter()
            .flat_map(|e| e.triangles.iter())
            .next()
            .ok_or("/terrain has no triangle list")?;
        Ok(Self {
            points: tri.points.iter().map(|p| [p.x, p.y, p.z]).collect(),
            colors: tri.colors.iter().map(|c| [c.r, c.g, c.b]).collect(),
            indices: tri.indices.clone(),
        })
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Water colour for speed fraction `s` in [0, 1]: deep blue at rest to light cyan fast (blue
/// always the strongest channel, so water never reads as terrain).
pub fn water(s: f64) -> [f64; 3] {
    let s = s.clamp(0.0, 1.0);
    [0.05 + 0.5 * s, 0.25 + 0.65 * s, 0.75 + 0.25 * s]
}

/// Where `snap` lands in a `width`×`height` image for `view`: a map from local metres to
/// (pixel x, pixel y, depth), fitted to the terrain (and the fluid) with a margin.
pub struct Projector {
    basis: ([f64; 3], [f64; 3], [f64; 3]),
    scale: f64,
    offset: (f64, f64),
}

impl Projector {
    /// Fits the view of `surface` and `points` into `size` pixels, a strip kept at the
    /// top for the title.
    pub fn fit(view: &View, surface: &Surface, points: &[[f32; 3]], size: (u32, u32)) -> Self {
        let basis = view.basis();
        let (mut u0, mut u1, mut v0, mut v1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let all = surface
            .points
            .iter()
            .copied()
            .chain(points.iter().map(|p| p.map(f64::from)));
        for p in all {
            let (u, v) = (dot(p, basis.0), dot(p, basis.1));
            (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
        }
        if u0 > u1 {
            (u0, u1, v0, v1) = (0.0, 1.0, 0.0, 1.0);
        }
        let (w, h) = (f64::from(size.0), f64::from(size.1) - TITLE_PX);
        let scale = 0.94 * (w / (u1 - u0).max(1e-9)).min(h / (v1 - v0).max(1e-9));
        let offset = (
            0.5 * (w - scale * (u1 - u0)) - scale * u0,
            TITLE_PX + 0.5 * (h - scale * (v1 - v0)) + scale * v1,
        );
        Self {
            basis,
            scale,
            offset,
        }
    }

    /// (pixel x, pixel y, depth along the view) of `p`.
    pub fn project(&self, p: [f64; 3]) -> (f64, f64, f64) {
        let (r, u, f) = self.basis;
        let x = self.offset.0 + self.scale * dot(p, r);
        let y = self.offset.1 - self.scale * dot(p, u);
        (x, y, dot(p, f))
    }
}

/// Pixels kept above the picture for the title.
const TITLE_PX: f64 = 34.0;

/// Renders `snap` seen from `view` into a PNG of `size` pixels at `path`.
pub fn render(
    path: &Path,
    view: &View,
    snap: &Snapshot,
    size: (u32, u32),
) -> Result<(), WriteError> {
    let (w, h) = (size.0 as usize, size.1 as usize);
    let extent: Vec<[f32; 3]> = snap.points.iter().chain(snap.boundary).copied().collect();
    let proj = Projector::fit(view, snap.surface, &extent, size);
    let mut depth = vec![f64::INFINITY; w * h];
    let mut rgb = vec![[1.0f64, 1.0, 1.0]; w * h];
    let sun = {
        let s = [-1.0f64, 1.0, 1.5];
        let n = dot(s, s).sqrt();
        s.map(|c| c / n)
    };
    for t in snap.surface.indices.chunks_exact(3) {
        let k = [t[0] as usize, t[1] as usize, t[2] as usize];
        let p = k.map(|i| snap.surface.points[i]);
        let mut n = cross(
            [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]],
            [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]],
        );
        if n[2] < 0.0 {
            n = n.map(|c| -c);
        }
        let len = dot(n, n).sqrt().max(1e-12);
        let light = 0.35 + 0.65 * (dot(n, sun) / len).max(0.0);
        let q = p.map(|x| proj.project(x));
        let c = k.map(|i| snap.surface.colors[i]);
        fill_triangle(&q, w, h, |i, bary, z| {
            if z < depth[i] {
                depth[i] = z;
                rgb[i] = [0, 1, 2].map(|ch| {
                    light * (bary[0] * c[0][ch] + bary[1] * c[1][ch] + bary[2] * c[2][ch])
                });
            }
        });
    }
    // Discs a little wider than the spacing, so that a layer of particles reads as water.
    let r_px = (0.7 * snap.spacing * proj.scale).max(1.2);
    let vmax = snap.speed_max.max(1e-9);
    let discs = snap.points.iter().enumerate().map(|(k, p)| {
        let s = snap.speed.get(k).map_or(0.0, |&v| f64::from(v) / vmax);
        (p, water(s))
    });
    // Boundary and paddle discs are depth-tested among themselves and against the terrain,
    // but drawn under the fluid: a tank's walls and the paddle do not hide the water.
    let grey = snap.boundary.iter().map(|p| (p, [0.62, 0.6, 0.56], true));
    let mut grey_depth = vec![f64::INFINITY; w * h];
    for (p, col, is_grey) in grey.chain(discs.map(|(p, c)| (p, c, false))) {
        let (x, y, z) = proj.project(p.map(f64::from));
        let (xa, xb) = ((x - r_px).floor().max(0.0), (x + r_px).ceil());
        let (ya, yb) = ((y - r_px).floor().max(0.0), (y + r_px).ceil());
        for py in ya as usize..(yb as usize).min(h) {
            for px in xa as usize..(xb as usize).min(w) {
                let (dx, dy) = ((px as f64 + 0.5 - x) / r_px, (py as f64 + 0.5 - y) / r_px);
                let d2 = dx * dx + dy * dy;
                if d2 > 1.0 {
                    continue;
                }
                // A sphere's front: nearer at its centre; lit from the upper left.
                let zz = z - snap.spacing * 0.5 * (1.0 - d2).sqrt();
                let i = py * w + px;
                let front = if is_grey {
                    zz < depth[i] && zz < grey_depth[i]
                } else {
                    zz < depth[i]
                };
                if front {
                    if is_grey {
                        grey_depth[i] = zz;
                    } else {
                        depth[i] = zz;
                    }
                    let shade = 0.75 + 0.25 * (1.0 - d2).sqrt() - 0.1 * (dx + dy).max(0.0);
                    rgb[i] = col.map(|c| (c * shade).min(1.0));
                }
            }
        }
    }
    register_fonts();
    let err = |e: String| WriteError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    };
    let root = BitMapBackend::new(path, size).into_drawing_area();
    for (i, c) in rgb.iter().enumerate() {
        let [r, g, b] = c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
        root.draw_pixel(((i % w) as i32, (i / w) as i32), &RGBColor(r, g, b))
            .map_err(|e| err(e.to_string()))?;
    }
    root.draw(&Text::new(
        snap.title.clone(),
        (10, 8),
        (FONT, 20).into_font().color(&BLACK),
    ))
    .map_err(|e| err(e.to_string()))?;
    // The speed scale, bottom right.
    let (bx, by, bw) = (w as i32 - 230, h as i32 - 24, 120);
    for k in 0..bw {
        let [r, g, b] = water(f64::from(k) / f64::from(bw - 1)).map(|v| (v * 255.0) as u8);
        root.draw(&PathElement::new(
            vec![(bx + k, by), (bx + k, by + 12)],
            RGBColor(r, g, b),
        ))
        .map_err(|e| err(e.to_string()))?;
    }
    root.draw(&Text::new(
        format!("0–{:.0} m/s", snap.speed_max),
        (bx + bw + 6, by - 2),
        (FONT, 14).into_font().color(&BLACK),
    ))
    .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Calls `f(pixel, barycentric, depth)` for every pixel centre inside the projected triangle.
fn fill_triangle(
    q: &[(f64, f64, f64); 3],
    w: usize,
    h: usize,
    mut f: impl FnMut(usize, [f64; 3], f64),
) {
    let area = (q[1].0 - q[0].0) * (q[2].1 - q[0].1) - (q[2].0 - q[0].0) * (q[1].1 - q[0].1);
    if area.abs() < 1e-12 {
        return;
    }
    let x0 = q
        .iter()
        .map(|p| p.0)
        .fold(f64::MAX, f64::min)
        .floor()
        .max(0.0) as usize;
    let x1 = q
        .iter()
        .map(|p| p.0)
        .fold(f64::MIN, f64::max)
        .ceil()
        .min(w as f64) as usize;
    let y0 = q
        .iter()
        .map(|p| p.1)
        .fold(f64::MAX, f64::min)
        .floor()
        .max(0.0) as usize;
    let y1 = q
        .iter()
        .map(|p| p.1)
        .fold(f64::MIN, f64::max)
        .ceil()
        .min(h as f64) as usize;
    for py in y0..y1 {
        for px in x0..x1 {
            let (x, y) = (px as f64 + 0.5, py as f64 + 0.5);
            let e = |a: (f64, f64, f64), b: (f64, f64, f64)| {
                ((b.0 - a.0) * (y - a.1) - (x - a.0) * (b.1 - a.1)) / area
            };
            let b = [e(q[1], q[2]), e(q[2], q[0]), e(q[0], q[1])];
            if b.iter().all(|&v| v >= -1e-9) {
                let z = b[0] * q[0].2 + b[1] * q[1].2 + b[2] * q[2].2;
                f(py * w + px, b, z);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_parse_and_refuse() {
        assert_eq!(View::parse("top").unwrap().elevation, 90.0);
        assert_eq!(View::parse("45, 20").unwrap().azimuth, 45.0);
        assert!(View::parse("side")
            .unwrap_err()
            .contains("front, back, top"));
        assert!(View::parse("0,0").is_err());
    }

    /// Top view, north up: east is right, north is up in the picture.
    #[test]
    fn the_top_view_keeps_north_up_and_east_right() {
        let v = View::parse("top").unwrap();
        let s = Surface {
            points: vec![[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [0.0, 100.0, 0.0]],
            colors: vec![[0.5; 3]; 3],
            indices: vec![0, 1, 2],
        };
        let p = Projector::fit(&v, &s, &[], (200, 234));
        let (o, e, n) = (
            p.project([0.0, 0.0, 0.0]),
            p.project([100.0, 0.0, 0.0]),
            p.project([0.0, 100.0, 0.0]),
        );
        assert!(e.0 > o.0 + 150.0 && (e.1 - o.1).abs() < 1e-9);
        assert!(n.1 < o.1 - 150.0 && (n.0 - o.0).abs() < 1e-9);
    }
}
