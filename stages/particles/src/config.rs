//! The `[particles]` and `[wavemaker]` scene sections.

use crate::{MotionKind, SolidConfig};
use runup_state::Transfer;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Scene section `[particles]`: resolution and the kind of set-up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticlesConfig {
    /// Fluid lattice spacing dp \[m\] (paper: 13 m). Particle mass is ρ0·dp³.
    pub fluid_spacing: f64,
    /// Boundary particle spacing \[m\] (paper: 10 m). Default: dp in a tank, dp·10/13 on a coast.
    #[serde(default)]
    pub boundary_spacing: Option<f64>,
    /// Reference density ρ0 [kg/m³]. Default 1000.
    #[serde(default = "default_rho0")]
    pub rho0: f64,
    /// Boundary repulsion radius r0 \[m\]: boundary particles push fluid closer than this, and
    /// fluid is placed no closer. Default 0.75·max(dp, boundary spacing); in
    /// [boundary spacing/2, 2·dp].
    #[serde(default)]
    pub repulsion_radius: Option<f64>,
    /// Extra height above the highest water or terrain that fluid may reach before it is
    /// counted as lost \[m\]. Default: 4× the water depth.
    #[serde(default)]
    pub headroom: Option<f64>,
    /// Layers of boundary particles in a tank's floor and walls, a coast's walls and the
    /// piston. Default: a kernel support deep, ceil(2h / boundary spacing). Fewer are thin
    /// walls: less memory, and fluid closer to a wall face than 2h − (n + ½)·bs has a
    /// truncated support (docs/accuracy.md, Thin walls). In [1, 8].
    #[serde(default)]
    pub wall_layers: Option<u32>,
    /// The set-up: `"coast"` (ocean on the scene's DEM) or `"tank"` (needs `[particles.tank]`).
    pub setup: Setup,
    /// Still-water level of the ocean on a coast [m, same datum as the DEM]. Default 0.
    #[serde(default)]
    pub sea_level: f64,
    /// A local `[x, y]` \[m\] in the sea: on a coast, fluid fills only the water connected to it
    /// (inland basins below sea level stay dry). Default: the deepest water column on the
    /// wave-maker's stroke side (or anywhere, without a wave-maker).
    #[serde(default)]
    pub ocean_seed: Option<[f64; 2]>,
    /// The tank, for `setup = "tank"`.
    #[serde(default)]
    pub tank: Option<TankConfig>,
    /// Walls closing a coast's open sides (`[particles.walls]`).
    #[serde(default)]
    pub walls: WallsConfig,
    /// Spatial dimensions: 3 (default), or 2 for a tank in the x–z plane (one particle
    /// layer at y = 0, masses per metre of width, a 2D kernel): a 2D flume costs 2D. A coast
    /// in 2D is its profile along `[particles.transect]`.
    #[serde(default = "default_dimensions")]
    pub dimensions: u8,
    /// Fixed solids in a tank (`[[particles.solids]]`): boxes, cylinders, cones, STL meshes.
    #[serde(default)]
    pub solids: Vec<SolidConfig>,
    /// A coast's profile for `dimensions = 2` (`[particles.transect]`): the 2D flume along it
    /// (see [`crate::flume`]).
    #[serde(default)]
    pub transect: Option<crate::TransectConfig>,
}

/// Layers of spacing `bs` a kernel support `support` deep (at least 1).
pub(crate) fn full_layers(support: f64, bs: f64) -> usize {
    (support / bs - 1e-9).ceil().max(1.0) as usize
}

fn default_dimensions() -> u8 {
    3
}

fn default_rho0() -> f64 {
    1000.0
}

/// What the particles fill.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Setup {
    /// Ocean below `sea_level` on a DEM (scene `[dem]`), closed by walls, with the wave-maker.
    Coast,
    /// A rectangular tank with fluid boxes (`[particles.tank]`).
    Tank,
}

/// A rectangular tank [0, Lx] × [0, Ly] × [0, Lz] with a floor and four walls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankConfig {
    /// Tank size [Lx, Ly, Lz] \[m\].
    pub size: [f64; 3],
    /// Blocks of water; each is at hydrostatic density below its own top. Water is placed only
    /// above the floor and outside the solids.
    pub fluid: Vec<FluidBox>,
    /// The floor's profile: points `[x, z]` \[m\], x increasing, the bed piecewise linear
    /// between them and level beyond the first and last (e.g. flat, then a 1:20 beach:
    /// `[[0, 0], [10, 0], [30, 1]]`). Default: flat at z = 0.
    #[serde(default)]
    pub floor: Vec<[f64; 2]>,
    /// How the floor profile becomes boundary particles (default `"fitted"`).
    #[serde(default)]
    pub floor_sampling: FloorSampling,
}

/// How a tank's floor profile is sampled to boundary particles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FloorSampling {
    /// Layers parallel to the bed, half a spacing and then whole spacings below it: a smooth
    /// slope.
    #[default]
    Fitted,
    /// The tank's lattice nodes under the bed: a staircase of steps one spacing high.
    Lattice,
}

/// An axis-aligned block of water.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidBox {
    /// Lower corner \[m\].
    pub min: [f64; 3],
    /// Upper corner \[m\].
    pub max: [f64; 3],
}

/// Scene section `[particles.walls]` for coasts: vertical walls closing the DEM's sides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WallsConfig {
    /// Generate the walls. Default true.
    pub enabled: bool,
    /// Walls rise to sea level plus this height \[m\] (or the terrain, if higher). Default 100 m.
    pub height: f64,
}

impl Default for WallsConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            height: 100.0,
        }
    }
}

/// Scene section `[wavemaker]`: a vertical paddle on a line, moving along the left-hand normal
/// of start → end by the law `motion` (default eq. (7) of the paper, v = v_max·sin(π f t / 2)
/// until `stop_time`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WavemakerConfig {
    /// First end of the piston line, [x, y] in `frame`. Give `start` and `end`, or `aim`.
    #[serde(default)]
    pub start: Option<[f64; 2]>,
    /// Second end of the piston line, [x, y] in `frame`. The piston moves to the left of
    /// start → end.
    #[serde(default)]
    pub end: Option<[f64; 2]>,
    /// Coordinates of `start`/`end`: `"local"` metres (default) or `"map"`, the DEM file's own
    /// coordinates (lon/lat degrees for geographic DEMs).
    #[serde(default)]
    pub frame: LineFrame,
    /// Place the piston by its angle to the coast instead of by `start`/`end`
    /// (`[wavemaker.aim]`).
    #[serde(default)]
    pub aim: Option<AimConfig>,
    /// The piston spans from below the lowest seabed on its line up to this height above the
    /// water surface \[m\]. Default 100 m.
    #[serde(default = "default_piston_top")]
    pub top: f64,
    /// How far the piston reaches below the still water \[m\]: a paddle that leaves a gap
    /// under it. Default: through the seabed (a full-depth piston). Not for a flap, whose lower
    /// edge is its hinge.
    #[serde(default)]
    pub draft: Option<f64>,
    /// The motion law: `"sinusoidal"` (eq. 7, the default), `"series"`, `"solitary"`, `"flap"`
    /// or `"elevation"` (see [`runup_state::Motion`]). Each uses only its own keys below.
    #[serde(default)]
    pub motion: MotionKind,
    /// Sinusoidal: peak piston speed v_max [m/s] (paper: 180). Required for that motion.
    #[serde(default)]
    pub v_max: Option<f64>,
    /// Sinusoidal: frequency parameter f of eq. (7) (paper: 0.2). Required for that motion.
    #[serde(default)]
    pub f: Option<f64>,
    /// The motion is frozen at this time \[s\] (position held, at rest after it). Default 10 s
    /// (the paper) for sinusoidal and flap; none for series, solitary and elevation.
    #[serde(default)]
    pub stop_time: Option<f64>,
    /// Series: file of piston displacement \[m\] against time \[s\] (two columns); elevation:
    /// file of the free-surface elevation η \[m\] above the still water at the paddle against
    /// time \[s\]. A relative path is resolved from the scene file's folder and stored absolute.
    #[serde(default)]
    pub series: Option<PathBuf>,
    /// Elevation: how the record becomes the paddle's motion, `"long_wave"` (Goring's piston,
    /// the default) or `"linear"` (the first-order piston transfer per frequency); see
    /// [`runup_state::Elevation`].
    #[serde(default)]
    pub transfer: Option<Transfer>,
    /// Solitary: wave height H \[m\]. Required for that motion.
    #[serde(default)]
    pub height: Option<f64>,
    /// Solitary and elevation: still-water depth d \[m\]. Default: the water depth at the
    /// paddle.
    #[serde(default)]
    pub depth: Option<f64>,
    /// Flap: depth of the hinge line below the still water \[m\]. Default: the water depth at
    /// the paddle (hinged on the bed).
    #[serde(default)]
    pub hinge_depth: Option<f64>,
    /// Flap: angle amplitude θ_max \[rad\], in (0, π/2). Required for that motion.
    #[serde(default)]
    pub amplitude: Option<f64>,
    /// Flap: period of θ(t) = θ_max sin(2π t / period) \[s\]. Required for that motion.
    #[serde(default)]
    pub period: Option<f64>,
    /// Fill the water behind the piston too (a wave-maker standing in open water, as the
    /// paper's "line in the ocean"); otherwise the piston's back side is dry within its span.
    /// Default false.
    #[serde(default)]
    pub water_behind: bool,
}

/// Coordinates of `wavemaker.start`/`end`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LineFrame {
    /// Local metres (x east, y north from the DEM's lower-left corner, or the tank's corner).
    #[default]
    Local,
    /// The DEM file's coordinates (lon/lat for geographic DEMs); coasts only.
    Map,
}

/// Scene section `[wavemaker.aim]`: a piston line placed relative to the coast's mean
/// shoreline normal, so a scene can turn the incoming wave without touching the DEM.
///
/// The shoreline is every DEM node below sea level next to one at or above it; its mean
/// seaward normal is the mean of the unit downhill gradients there. The wave travels towards
/// the shore along that normal reversed, turned by `angle` (counter-clockwise seen from above);
/// the piston line, `length` long, is perpendicular to the travel direction, `distance` offshore
/// of the aim point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AimConfig {
    /// Turn of the wave's travel direction from straight onshore [degrees, counter-clockwise].
    /// Default 0.
    #[serde(default)]
    pub angle: f64,
    /// Distance of the piston line from the aim point, offshore \[m\].
    pub distance: f64,
    /// Length of the piston line \[m\].
    pub length: f64,
    /// Local [x, y] the wave is aimed at \[m\]. Default: the mean position of the shoreline.
    #[serde(default)]
    pub target: Option<[f64; 2]>,
}

fn default_piston_top() -> f64 {
    100.0
}

fn positive(key: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{key} = {v}: must be a positive, finite number"))
    }
}

impl ParticlesConfig {
    /// Boundary spacing in force (the default depends on the set-up).
    pub fn boundary_spacing(&self) -> f64 {
        self.boundary_spacing.unwrap_or(match self.setup {
            Setup::Tank => self.fluid_spacing,
            Setup::Coast => self.fluid_spacing * 10.0 / 13.0,
        })
    }

    /// Repulsion radius r0 in force.
    pub fn repulsion_radius(&self) -> f64 {
        self.repulsion_radius
            .unwrap_or_else(|| 0.75 * self.fluid_spacing.max(self.boundary_spacing()))
    }

    /// Boundary layers in force for a kernel support `support` = 2h \[m\]
    /// ([`ParticlesConfig::wall_layers`]).
    pub fn wall_layers(&self, support: f64) -> usize {
        self.wall_layers.map_or_else(
            || full_layers(support, self.boundary_spacing()),
            |n| n as usize,
        )
    }

    /// A warning when `wall_layers` leaves fluid near a wall without a full kernel support:
    /// with n layers (the deepest (n − ½)·bs beyond the face), fluid closer to the face than
    /// 2h − (n + ½)·bs misses the next layer.
    pub fn thin_walls_warning(&self, support: f64) -> Option<String> {
        let bs = self.boundary_spacing();
        let n = self.wall_layers(support);
        let within = support - (n as f64 + 0.5) * bs;
        (n < full_layers(support, bs) && within > 0.0).then(|| {
            format!(
                "particles.wall_layers = {n}: thin walls: fluid closer than {within:.4} m \
                 ({:.2} boundary spacings) to a wall face has a truncated kernel support \
                 (2h = {support:.4} m; {} layers give a full one; docs/accuracy.md, Thin walls)",
                within / bs,
                full_layers(support, bs)
            )
        })
    }

    /// Checks ranges; the message names the key and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        if let Some(n) = self.wall_layers {
            if !(1..=8).contains(&n) {
                return Err(format!(
                    "particles.wall_layers = {n}: allowed range is [1, 8] (leave it out for a \
                     kernel support's worth)"
                ));
            }
        }
        positive("particles.fluid_spacing", self.fluid_spacing)?;
        positive("particles.rho0", self.rho0)?;
        let bs = self.boundary_spacing();
        positive("particles.boundary_spacing", bs)?;
        if bs > 1.5 * self.fluid_spacing {
            return Err(format!(
                "particles.boundary_spacing = {bs}: must be at most 1.5 × fluid_spacing ({}) or \
                 fluid leaks between boundary particles",
                1.5 * self.fluid_spacing
            ));
        }
        let r0 = self.repulsion_radius();
        positive("particles.repulsion_radius", r0)?;
        if r0 < 0.5 * bs || r0 > 2.0 * self.fluid_spacing {
            return Err(format!(
                "particles.repulsion_radius = {r0}: allowed range is [{:.4}, {:.4}] \
                 (≥ boundary_spacing/2, ≤ 2·fluid_spacing)",
                0.5 * bs,
                2.0 * self.fluid_spacing
            ));
        }
        if let Some(h) = self.headroom {
            positive("particles.headroom", h)?;
        }
        self.walls.validate()?;
        if self
            .ocean_seed
            .is_some_and(|s| !(s[0].is_finite() && s[1].is_finite()))
        {
            return Err("particles.ocean_seed: coordinates must be finite".into());
        }
        if !self.sea_level.is_finite() {
            return Err("particles.sea_level: must be finite".into());
        }
        match (self.dimensions, self.setup, &self.transect) {
            (3, _, None) | (2, Setup::Tank, None) => {}
            (2, Setup::Coast, Some(t)) => t.validate()?,
            (2, Setup::Coast, None) => {
                return Err(
                    "particles.dimensions = 2 on a coast needs a [particles.transect] \
                            section (start = [x, y], end = [x, y], local metres): the 2D \
                            flume is the DEM's profile along it; or use setup = \"tank\""
                        .into(),
                )
            }
            (3, _, Some(_)) => {
                return Err(
                    "particles.transect: a transect is the line of a 2D coast; give \
                            particles.dimensions = 2, or remove [particles.transect]"
                        .into(),
                )
            }
            (2, Setup::Tank, Some(_)) => {
                return Err(
                    "particles.transect: transects are for coasts (setup = \"coast\" \
                            with a [dem]); a tank gives its bed as particles.tank.floor"
                        .into(),
                )
            }
            (d, _, _) => {
                return Err(format!("particles.dimensions = {d}: must be 2 or 3"));
            }
        }
        if self.setup == Setup::Tank && self.tank.is_none() {
            return Err("particles.setup = \"tank\" needs a [particles.tank] section".into());
        }
        if self.setup == Setup::Coast && !self.solids.is_empty() {
            return Err(
                "particles.solids: solids stand in tanks only; on a coast, raise them in \
                        the DEM"
                    .into(),
            );
        }
        let mut names = std::collections::HashSet::new();
        for (i, s) in self.solids.iter().enumerate() {
            s.validate(&format!("particles.solids[{i}]"))?;
            if !names.insert(s.name(i)) {
                return Err(format!(
                    "particles.solids[{i}].name = {:?}: another solid has this name; names \
                     must be unique",
                    s.name(i)
                ));
            }
        }
        if let Some(t) = &self.tank {
            for (c, &s) in t.size.iter().enumerate() {
                positive(&format!("particles.tank.size[{c}]"), s)?;
            }
            crate::solids::validate_floor(&t.floor, t.size)?;
            if t.fluid.is_empty() {
                return Err("particles.tank.fluid: give at least one fluid box".into());
            }
            for (i, b) in t.fluid.iter().enumerate() {
                for c in 0..3 {
                    if b.min[c] >= b.max[c]
                        || b.min[c].is_nan()
                        || b.min[c] < 0.0
                        || b.max[c] > t.size[c]
                    {
                        return Err(format!(
                            "particles.tank.fluid[{i}]: min[{c}] = {} and max[{c}] = {} must \
                             satisfy 0 ≤ min < max ≤ tank size {}",
                            b.min[c], b.max[c], t.size[c]
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

impl WallsConfig {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), String> {
        positive("walls.height", self.height)
    }
}

impl WavemakerConfig {
    /// Checks ranges; the message names the key and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        match (self.start, self.end, &self.aim) {
            (Some(a), Some(b), None) => {
                if a == b {
                    return Err("wavemaker.start and wavemaker.end must differ".into());
                }
                if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
                    return Err("wavemaker.start/end: coordinates must be finite".into());
                }
            }
            (None, None, Some(aim)) => {
                positive("wavemaker.aim.distance", aim.distance)?;
                positive("wavemaker.aim.length", aim.length)?;
                if !aim.angle.is_finite() || aim.angle.abs() >= 90.0 {
                    return Err(format!(
                        "wavemaker.aim.angle = {}: allowed range is (-90, 90) degrees from \
                         straight onshore",
                        aim.angle
                    ));
                }
                if aim
                    .target
                    .is_some_and(|t| !(t[0].is_finite() && t[1].is_finite()))
                {
                    return Err("wavemaker.aim.target: coordinates must be finite".into());
                }
            }
            (_, _, Some(_)) => {
                return Err(
                    "wavemaker: give either start and end, or [wavemaker.aim], not both".into(),
                )
            }
            _ => {
                return Err(
                    "wavemaker: give both start and end (the piston line), or a \
                            [wavemaker.aim] section"
                        .into(),
                )
            }
        }
        positive("wavemaker.top", self.top)?;
        if let Some(d) = self.draft {
            positive("wavemaker.draft", d)?;
            if self.motion == MotionKind::Flap {
                return Err(
                    "wavemaker.draft applies to a piston, not motion = \"flap\" (its \
                            lower edge is the hinge: set wavemaker.hinge_depth)"
                        .into(),
                );
            }
        }
        crate::wavemaker::validate(self)
    }

    /// `stop_time` in force: the key, or 10 s (the paper) for sinusoidal and flap, or never
    /// (∞) for series, solitary and elevation.
    pub fn stop_time(&self) -> f64 {
        self.stop_time.unwrap_or(match self.motion {
            MotionKind::Sinusoidal | MotionKind::Flap => 10.0,
            MotionKind::Series | MotionKind::Solitary | MotionKind::Elevation => f64::INFINITY,
        })
    }
}
