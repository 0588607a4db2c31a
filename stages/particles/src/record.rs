//! Forcing from a wave record (`wavemaker.motion = "elevation"`): a piston driven by a target
//! free-surface elevation η(t) at the paddle, read from a two-column file (time \[s\], η \[m\]
//! above the still water), as a far-field tsunami model or a flume's recorded input gives it.
//!
//! The record is the linear interpolant of its rows, and still water (η = 0) before the first
//! and after the last. It is turned into a paddle trajectory X(t) once, at construction, on a
//! fixed uniform grid (nodes X_j, V_j); between nodes X is the cubic Hermite interpolant of
//! (X_j, V_j) and the velocity its derivative, so [`Elevation::displacement`] and
//! [`Elevation::velocity`] are cheap, deterministic pure functions of t, and the velocity is
//! continuous. Two transfers ([`Transfer`], key `wavemaker.transfer`):
//!
//! * `"long_wave"` (default): Goring's (1978, §2.3) piston, the law of the solitary piston. The
//!   paddle moves with the depth-averaged velocity of a long wave of permanent form travelling
//!   at celerity c, which mass conservation gives as u = c η/(d + η): dX/dt = c η(X, t)/(d +
//!   η(X, t)). A record has no single celerity; we take that of the solitary wave as high as the
//!   record's crest, c = sqrt(g(d + η_max)) (η_max = max(max η, 0)), so that the record of a
//!   solitary wave gives Goring's solitary piston exactly (the local form c = sqrt(g(d + η))
//!   makes the solitary stroke 1.6%, 3.1%, 4.4% short at H/d = 0.1, 0.2, 0.3). The record is
//!   taken at the paddle's rest position x = 0, while Goring's η is the one at the moving
//!   paddle: a permanent-form wave has η(X, t) = η(0, t − X/c), so the law is integrated as
//!   dX/dt = c η_r(t − X/c)/(d + η_r(t − X/c)) (RK4, step at most a quarter of the record's
//!   shortest row interval). Using η_r(t) instead (no shift) would make a solitary wave's
//!   stroke 11.5% short at H/d = 0.2 (unit test `long_wave_reproduces_the_solitary_piston`).
//!   The paddle stops (held) once the shifted time t − X/c passes the record's end.
//! * `"linear"`: the first-order (Biesel) piston transfer, per frequency: a progressive wave
//!   η = (H/2) cos(kx − ωt) is made by the stroke X = (S/2) sin ωt with H/S = T(kd) =
//!   2(cosh 2kd − 1)/(sinh 2kd + 2kd), ω² = g k tanh kd (Dean & Dalrymple, Water Wave
//!   Mechanics, §6.2). The paddle velocity is in phase with η, u = G(ω) η with the real gain
//!   G = ω/T(kd), whose zero-frequency limit is the linear long-wave piston sqrt(g/d) (T → kd).
//!   The record is resampled uniformly (at its shortest row interval, at least 256 and at most
//!   8192 points), its first and last 5% brought to still water by a cosine taper, padded with as
//!   many zeros (no wrap-around), filtered by G with a direct real DFT (fixed-order sums), and the
//!   velocity integrated exactly (the mean velocity times t plus the periodic antiderivative of
//!   the rest, term by term). The record is read as the far-field progressive
//!   wave at the paddle's rest position; the evanescent near field is left out. The paddle stops
//!   (held) at the record's end.
//!
//! Records should start and end at still water: the long-wave paddle starts and stops with the
//! speed c η/(d + η) of the record's first and last rows.

use crate::wavemaker::WavemakerError;
use runup_state::{Elevation, Transfer};
use std::f64::consts::PI;
use std::path::Path;

/// Rows of a two-column file: times, values and the 1-based line of each row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Rows {
    /// Times \[s\], strictly increasing.
    pub t: Vec<f64>,
    /// The second column.
    pub v: Vec<f64>,
    /// Line of each row in the file.
    pub line: Vec<usize>,
}

/// Parses two columns, time \[s\] and `what` \[m\], separated by whitespace or a comma; `#` starts
/// a comment; blank lines are skipped. Times must increase strictly and there must be at least
/// two rows (`noun` names the file's kind in that message); `first` may refuse the first row's
/// value (its message). Errors name `file` and the line.
pub(crate) fn parse_rows(
    text: &str,
    file: &str,
    what: &str,
    noun: &str,
    first: &dyn Fn(f64) -> Option<String>,
) -> Result<Rows, WavemakerError> {
    let err = |line: usize, msg: String| WavemakerError::Series {
        file: file.to_string(),
        line,
        msg,
    };
    let mut rows = Rows {
        t: Vec::new(),
        v: Vec::new(),
        line: Vec::new(),
    };
    let mut last_line = 0;
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        last_line = line;
        let body = raw.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        let cols: Vec<&str> = body
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        if cols.len() != 2 {
            return Err(err(
                line,
                format!(
                    "expected 2 columns (time [s], {what} [m]), found {}: `{body}`",
                    cols.len()
                ),
            ));
        }
        let mut v = [0.0; 2];
        for (c, (tok, name)) in cols.iter().zip(["time", what]).enumerate() {
            v[c] = tok
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(line, format!("{name} `{tok}` is not a finite number")))?;
        }
        if let Some(&prev) = rows.t.last() {
            if v[0] <= prev {
                return Err(err(
                    line,
                    format!(
                        "time {} s does not increase (previous row: {prev} s); times must be \
                         strictly increasing",
                        v[0]
                    ),
                ));
            }
        } else if let Some(msg) = first(v[1]) {
            return Err(err(line, msg));
        }
        rows.t.push(v[0]);
        rows.v.push(v[1]);
        rows.line.push(line);
    }
    if rows.t.len() < 2 {
        return Err(err(
            last_line,
            format!(
                "{} data row(s); a {noun} needs at least 2 (time, {what}) rows",
                rows.t.len()
            ),
        ));
    }
    Ok(rows)
}

/// The linear interpolant of the rows, 0 outside them.
fn interpolate(r: &Rows, t: f64) -> f64 {
    let j = r.t.partition_point(|&ti| ti <= t);
    if j == 0 || t > r.t[r.t.len() - 1] {
        return 0.0;
    }
    if j == r.t.len() {
        return r.v[j - 1];
    }
    let a = (t - r.t[j - 1]) / (r.t[j] - r.t[j - 1]);
    r.v[j - 1] + a * (r.v[j] - r.v[j - 1])
}

/// Most grid nodes of a long-wave trajectory.
const MAX_NODES: usize = 1 << 18;
/// Most resampled points of the linear transfer's record.
const MAX_SAMPLES: usize = 8192;
/// Fraction of the record tapered to still water at each end (linear transfer).
const TAPER: f64 = 0.05;

/// Reads the record file `path` (see [`parse_elevation`]).
pub fn read_elevation(
    path: &Path,
    transfer: Transfer,
    depth: f64,
    gravity: f64,
) -> Result<Elevation, WavemakerError> {
    let file = path.display().to_string();
    let text = std::fs::read(path).map_err(|err| WavemakerError::Io {
        file: file.clone(),
        err,
    })?;
    parse_elevation(
        &String::from_utf8_lossy(&text),
        &file,
        transfer,
        depth,
        gravity,
    )
}

/// Parses a record, two columns time \[s\] and η \[m\] above the still water (the series
/// file's rules: `#` comments, comma or whitespace, at least two rows, strictly increasing
/// times), and builds the paddle's trajectory in depth `depth` \[m\] under gravity `gravity`
/// [m/s²]. Times must be ≥ 0 and η > −depth; errors name `file` and the line.
pub fn parse_elevation(
    text: &str,
    file: &str,
    transfer: Transfer,
    depth: f64,
    gravity: f64,
) -> Result<Elevation, WavemakerError> {
    let rows = parse_rows(text, file, "elevation", "record", &|_| None)?;
    let err = |i: usize, msg: String| WavemakerError::Series {
        file: file.to_string(),
        line: rows.line[i],
        msg,
    };
    if rows.t[0] < 0.0 {
        return Err(err(
            0,
            format!(
                "time {} s is negative: the run starts at t = 0; shift the record's times \
                 (add {} s to every time)",
                rows.t[0], -rows.t[0]
            ),
        ));
    }
    if let Some(i) = rows.v.iter().position(|&e| e <= -depth) {
        return Err(err(
            i,
            format!(
                "elevation {} m is at or below −depth (d = {depth} m at the paddle, from \
                 `wavemaker.depth` or the water there): the paddle would stand dry; η is \
                 measured above the still water",
                rows.v[i]
            ),
        ));
    }
    Ok(from_rows(&rows, transfer, depth, gravity, true))
}

/// Builds the trajectory of validated rows; `shift` evaluates the long-wave law at the
/// moving paddle (false: at the rest position, for the unit test's comparison).
pub(crate) fn from_rows(r: &Rows, transfer: Transfer, d: f64, g: f64, shift: bool) -> Elevation {
    let n = r.t.len();
    let peak = r.v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let low = r.v.iter().copied().fold(f64::INFINITY, f64::min);
    let duration = r.t[n - 1] - r.t[0];
    let min_dt =
        r.t.windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
    let (celerity, h, x, v) = match transfer {
        Transfer::LongWave => {
            let c = (g * (d + peak.max(0.0))).sqrt();
            let (h, x, v) = long_wave(r, d, c, min_dt, shift);
            (c, h, x, v)
        }
        Transfer::Linear => {
            let (h, x, v) = linear(r, d, g, duration, min_dt);
            ((g * d).sqrt(), h, x, v)
        }
    };
    Elevation {
        transfer,
        depth: d,
        celerity,
        rows: n,
        span: [r.t[0], r.t[n - 1]],
        range: [peak, low],
        t0: r.t[0],
        h,
        x,
        v,
    }
}

/// Goring's law dX/dt = c η_r(τ)/(d + η_r(τ)), τ = t − X/c (or t without `shift`), by RK4 on a
/// uniform grid from the record's first time until τ passes its last: (step, X_j, V_j).
fn long_wave(r: &Rows, d: f64, c: f64, min_dt: f64, shift: bool) -> (f64, Vec<f64>, Vec<f64>) {
    let n = r.t.len();
    let (t0, t_last) = (r.t[0], r.t[n - 1]);
    let duration = t_last - t0;
    let peak = r.v.iter().copied().fold(0.0, f64::max);
    // dτ/dt = 1 − u/c = d/(d + η) ≥ d/(d + η_max): the motion lasts at most this long.
    let longest = duration * (1.0 + peak / d);
    let h = (0.25 * min_dt)
        .min(duration / 8192.0)
        .max(longest / (MAX_NODES - 2) as f64);
    let tau = |t: f64, x: f64| if shift { t - x / c } else { t };
    let rhs = |t: f64, x: f64| {
        let e = interpolate(r, tau(t, x));
        c * e / (d + e)
    };
    let (mut x, mut v) = (vec![0.0], vec![rhs(t0, 0.0)]);
    let mut j = 0;
    while tau(t0 + j as f64 * h, x[j]) < t_last && x.len() < MAX_NODES {
        let (t, xj) = (t0 + j as f64 * h, x[j]);
        let k1 = v[j];
        let k2 = rhs(t + 0.5 * h, xj + 0.5 * h * k1);
        let k3 = rhs(t + 0.5 * h, xj + 0.5 * h * k2);
        let k4 = rhs(t + h, xj + h * k3);
        let next = xj + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        x.push(next);
        v.push(rhs(t + h, next));
        j += 1;
    }
    // The paddle is at rest once the record has passed.
    *v.last_mut().unwrap() = 0.0;
    (h, x, v)
}

/// kd of the angular frequency `omega` in depth `d`: the root of kd tanh kd = ω² d/g (Newton
/// from Fenton & McKee's (1990) explicit approximation).
pub fn wavenumber_depth(omega: f64, d: f64, g: f64) -> f64 {
    let y = omega * omega * d / g;
    if y <= 0.0 {
        return 0.0;
    }
    let mut x = y / y.powf(0.75).tanh().powf(2.0 / 3.0);
    for _ in 0..50 {
        let th = x.tanh();
        let f = x * th - y;
        let step = f / (th + x * (1.0 - th * th));
        x -= step;
        if step.abs() <= 1e-15 * x {
            break;
        }
    }
    x
}

/// The first-order piston transfer H/S = 2(cosh 2kd − 1)/(sinh 2kd + 2kd) at `kd` (written
/// 4 sinh² kd/(sinh 2kd + 2kd), which keeps its precision as kd → 0, where it is ≈ kd).
pub fn piston_transfer(kd: f64) -> f64 {
    if kd > 20.0 {
        return 2.0;
    }
    4.0 * kd.sinh().powi(2) / ((2.0 * kd).sinh() + 2.0 * kd)
}

/// The paddle velocity per unit η of a linear progressive wave of angular frequency `omega`:
/// G = ω/T(kd) [1/s]; its limit as ω → 0 is sqrt(g/d).
fn gain(omega: f64, d: f64, g: f64) -> f64 {
    let kd = wavenumber_depth(omega, d, g);
    if kd < 1e-6 {
        return (g / d).sqrt();
    }
    omega / piston_transfer(kd)
}

/// The linear transfer of the record: (step, X_j, V_j) on a uniform grid over the record.
fn linear(r: &Rows, d: f64, g: f64, duration: f64, min_dt: f64) -> (f64, Vec<f64>, Vec<f64>) {
    let t0 = r.t[0];
    let m = ((duration / min_dt.min(duration / 256.0)).round() as usize + 1).min(MAX_SAMPLES);
    let h = duration / (m - 1) as f64;
    let taper = TAPER * duration;
    let y: Vec<f64> = (0..m)
        .map(|j| {
            let t = t0 + j as f64 * h;
            let edge = (t - t0).min(duration - (t - t0));
            let w = if edge < taper {
                0.5 * (1.0 - (PI * edge / taper).cos())
            } else {
                1.0
            };
            w * interpolate(r, t)
        })
        .collect();
    // Zero padding to N = 2m: the filter's response does not wrap onto the record.
    let nn = 2 * m;
    let (cos, sin): (Vec<f64>, Vec<f64>) = (0..nn)
        .map(|q| (2.0 * PI * q as f64 / nn as f64).sin_cos())
        .map(|(s, c)| (c, s))
        .unzip();
    let half = nn / 2;
    // Forward: A_q = Σ_j y_j e^{−2πi jq/N}, times the gain, for q = 0..N/2.
    let spectrum: Vec<(f64, f64)> = (0..=half)
        .map(|q| {
            let (mut re, mut im, mut idx) = (0.0, 0.0, 0usize);
            for &yj in &y {
                re += yj * cos[idx];
                im -= yj * sin[idx];
                idx += q;
                if idx >= nn {
                    idx -= nn;
                }
            }
            let gq = gain(2.0 * PI * q as f64 / (nn as f64 * h), d, g);
            (gq * re, gq * im)
        })
        .collect();
    // Inverse (real signal): u_j = (1/N)[B_0 + 2 Σ_{0<q<N/2} Re(B_q e^{2πi jq/N}) + B_{N/2}(−1)^j],
    // and its integral exactly: the mean velocity B_0/N times t plus the periodic antiderivative
    // P_j = (2/N) Σ Re(B_q/(iω_q) e^{2πi jq/N}) of the rest (the Nyquist term's is 0 at nodes).
    let omega = |q: usize| 2.0 * PI * q as f64 / (nn as f64 * h);
    let (v, p): (Vec<f64>, Vec<f64>) = (0..m)
        .map(|j| {
            let (mut s, mut pj) = (spectrum[0].0, 0.0);
            let mut idx = 0usize;
            for (q, b) in spectrum.iter().enumerate().take(half).skip(1) {
                idx += j;
                if idx >= nn {
                    idx -= nn;
                }
                s += 2.0 * (b.0 * cos[idx] - b.1 * sin[idx]);
                pj += 2.0 * (b.1 * cos[idx] + b.0 * sin[idx]) / omega(q);
            }
            let nyq = spectrum[half].0;
            s += if j % 2 == 0 { nyq } else { -nyq };
            (s / nn as f64, pj / nn as f64)
        })
        .unzip();
    let drift = spectrum[0].0 / nn as f64;
    let x = (0..m).map(|j| p[j] - p[0] + drift * j as f64 * h).collect();
    (h, x, v)
}

#[cfg(test)]
mod tests;
