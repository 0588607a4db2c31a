//! Fixed solids inside a tank (`[[particles.solids]]`) and the tank's floor profile
//! (`particles.tank.floor`): their scene keys, checks and inside tests.
//!
//! A solid is a region of space; [`crate::fill`] turns the floor and every solid into boundary
//! particles on the tank's lattice, a full kernel support deep below their surface.

use runup_state::Vec3;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Scene entry `[[particles.solids]]`: a fixed obstacle in a tank, filled with boundary
/// particles. `shape` picks the keys that apply; keys of another shape are refused.
///
/// ```toml
/// [[particles.solids]]            # a box
/// name = "obstacle"
/// shape = "box"
/// min = [0.6, 0.0, 0.0]
/// max = [0.76, 0.16, 0.16]
///
/// [[particles.solids]]            # a vertical cylinder (axis x, y or z), from its base centre
/// shape = "cylinder"
/// centre = [1.0, 0.5, 0.0]
/// radius = 0.1
/// length = 0.4
///
/// [[particles.solids]]            # a (truncated) cone standing on its base: an island
/// shape = "cone"
/// centre = [12.96, 13.8, 0.0]
/// radius = 3.6                    # at the base
/// top_radius = 1.1                # 0 for a full cone
/// height = 0.625
///
/// [[particles.solids]]            # a closed triangle mesh (binary or ASCII STL)
/// shape = "mesh"
/// file = "pier.stl"               # relative to the scene file's folder
/// scale = 0.001                   # mesh units to metres (default 1)
/// offset = [2.0, 0.0, 0.0]        # added after scaling (default 0)
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidConfig {
    /// Name in `runup check` and in the loads output: letters, digits, `_`, `-`. Default
    /// `solid<i>` (its index in the list).
    #[serde(default)]
    pub name: Option<String>,
    /// `"box"`, `"cylinder"`, `"cone"` or `"mesh"`.
    pub shape: ShapeKind,
    /// Box: lower corner \[m\].
    #[serde(default)]
    pub min: Option<[f64; 3]>,
    /// Box: upper corner \[m\].
    #[serde(default)]
    pub max: Option<[f64; 3]>,
    /// Cylinder and cone: centre of the base \[m\].
    #[serde(default)]
    pub centre: Option<[f64; 3]>,
    /// Cylinder: its axis, `"x"`, `"y"` or `"z"` (default `"z"`, standing).
    #[serde(default)]
    pub axis: Option<Axis>,
    /// Cylinder: radius; cone: radius at the base \[m\].
    #[serde(default)]
    pub radius: Option<f64>,
    /// Cylinder: length along its axis from the base centre \[m\].
    #[serde(default)]
    pub length: Option<f64>,
    /// Cone: radius at the top \[m\] (0 for a full cone; default 0).
    #[serde(default)]
    pub top_radius: Option<f64>,
    /// Cone: height above the base \[m\].
    #[serde(default)]
    pub height: Option<f64>,
    /// Mesh: STL file; a relative path is resolved from the scene file's folder.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// Mesh: factor from the file's units to metres (default 1).
    #[serde(default)]
    pub scale: Option<f64>,
    /// Mesh: offset added after scaling \[m\] (default 0).
    #[serde(default)]
    pub offset: Option<[f64; 3]>,
}

/// The shapes a solid can take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// Axis-aligned box (`min`, `max`).
    Box,
    /// Circular cylinder along a coordinate axis (`centre`, `axis`, `radius`, `length`).
    Cylinder,
    /// Vertical (truncated) cone (`centre`, `radius`, `top_radius`, `height`).
    Cone,
    /// Closed triangle mesh from an STL file (`file`, `scale`, `offset`).
    Mesh,
}

/// A coordinate axis.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// East.
    X,
    /// North.
    Y,
    /// Up.
    #[default]
    Z,
}

impl Axis {
    fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// A solid placed in the tank's frame, ready for inside tests.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Axis-aligned box.
    Box {
        /// Lower corner \[m\].
        min: Vec3,
        /// Upper corner \[m\].
        max: Vec3,
    },
    /// Cylinder along axis `axis` (0, 1, 2) from `base`, `length` long.
    Cylinder {
        /// Centre of the base \[m\].
        base: Vec3,
        /// Axis index (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// Radius \[m\].
        radius: f64,
        /// Length \[m\].
        length: f64,
    },
    /// Vertical truncated cone.
    Cone {
        /// Centre of the base \[m\].
        base: Vec3,
        /// Radius at the base \[m\].
        radius: f64,
        /// Radius at the top \[m\].
        top_radius: f64,
        /// Height \[m\].
        height: f64,
    },
    /// Closed triangle mesh (inside by ray parity).
    Mesh(crate::mesh::Mesh),
}

impl Shape {
    /// Whether `q` lies inside (boundary included).
    pub fn contains(&self, q: &Vec3) -> bool {
        match self {
            Shape::Box { min, max } => (0..3).all(|c| q[c] >= min[c] && q[c] <= max[c]),
            Shape::Cylinder {
                base,
                axis,
                radius,
                length,
            } => {
                let d = q - base;
                let a = d[*axis];
                let r2 = d.norm_squared() - a * a;
                (0.0..=*length).contains(&a) && r2 <= radius * radius
            }
            Shape::Cone {
                base,
                radius,
                top_radius,
                height,
            } => {
                let d = q - base;
                if !(0.0..=*height).contains(&d.z) {
                    return false;
                }
                let r = radius + (top_radius - radius) * d.z / height;
                d.x * d.x + d.y * d.y <= r * r
            }
            Shape::Mesh(m) => m.contains(q),
        }
    }

    /// Axis-aligned bounds `(min, max)` \[m\].
    pub fn bounds(&self) -> (Vec3, Vec3) {
        match self {
            Shape::Box { min, max } => (*min, *max),
            Shape::Cylinder {
                base,
                axis,
                radius,
                length,
            } => {
                let mut lo = base - Vec3::repeat(*radius);
                let mut hi = base + Vec3::repeat(*radius);
                lo[*axis] = base[*axis];
                hi[*axis] = base[*axis] + length;
                (lo, hi)
            }
            Shape::Cone {
                base,
                radius,
                top_radius,
                height,
            } => {
                let r = radius.max(*top_radius);
                (base - Vec3::new(r, r, 0.0), base + Vec3::new(r, r, *height))
            }
            Shape::Mesh(m) => m.bounds(),
        }
    }
}

/// The tank's floor: bed height z(x) \[m\], piecewise linear through `points` and constant
/// beyond the first and last.
#[derive(Debug, Clone, PartialEq)]
pub struct Floor {
    points: Vec<[f64; 2]>,
}

impl Floor {
    /// The flat floor z = 0.
    pub fn flat() -> Self {
        Self { points: vec![] }
    }

    /// A floor through `points` `[x, z]` (x strictly increasing; checked by the scene).
    pub fn new(points: &[[f64; 2]]) -> Self {
        Self {
            points: points.to_vec(),
        }
    }

    /// Bed height at `x` \[m\].
    pub fn at(&self, x: f64) -> f64 {
        let p = &self.points;
        match p.len() {
            0 => 0.0,
            _ if x <= p[0][0] => p[0][1],
            n if x >= p[n - 1][0] => p[n - 1][1],
            _ => {
                let k = p.partition_point(|q| q[0] <= x).max(1);
                let (a, b) = (p[k - 1], p[k]);
                a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
            }
        }
    }

    /// The profile's points `[x, z]`.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// The highest bed \[m\].
    pub fn top(&self) -> f64 {
        self.points.iter().map(|p| p[1]).fold(0.0, f64::max)
    }

    /// Whether the floor is flat at z = 0 everywhere.
    pub fn is_flat(&self) -> bool {
        self.points.iter().all(|p| p[1] == 0.0)
    }
}

fn allowed(kind: ShapeKind) -> &'static [&'static str] {
    match kind {
        ShapeKind::Box => &["min", "max"],
        ShapeKind::Cylinder => &["centre", "axis", "radius", "length"],
        ShapeKind::Cone => &["centre", "radius", "top_radius", "height"],
        ShapeKind::Mesh => &["file", "scale", "offset"],
    }
}

fn finite3(key: &str, v: [f64; 3]) -> Result<Vec3, String> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(Vec3::from(v))
    } else {
        Err(format!("{key} = {v:?}: coordinates must be finite"))
    }
}

fn positive(key: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{key} = {v}: must be a positive, finite number"))
    }
}

impl SolidConfig {
    /// The solid's name in force.
    pub fn name(&self, index: usize) -> String {
        self.name.clone().unwrap_or_else(|| format!("solid{index}"))
    }

    /// Checks the keys of its shape (present, in range) and refuses another shape's keys;
    /// `key` is the entry's path (`particles.solids[i]`).
    pub fn validate(&self, key: &str) -> Result<(), String> {
        if let Some(n) = &self.name {
            if n.is_empty()
                || !n
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(format!(
                    "{key}.name = {n:?}: use letters, digits, `_` and `-` only"
                ));
            }
        }
        let given = [
            ("min", self.min.is_some()),
            ("max", self.max.is_some()),
            ("centre", self.centre.is_some()),
            ("axis", self.axis.is_some()),
            ("radius", self.radius.is_some()),
            ("length", self.length.is_some()),
            ("top_radius", self.top_radius.is_some()),
            ("height", self.height.is_some()),
            ("file", self.file.is_some()),
            ("scale", self.scale.is_some()),
            ("offset", self.offset.is_some()),
        ];
        let ok = allowed(self.shape);
        for (k, set) in given {
            if set && !ok.contains(&k) {
                return Err(format!(
                    "{key}.{k}: not a key of shape = {:?} (its keys: {})",
                    self.shape,
                    ok.join(", ")
                ));
            }
        }
        let need = |k: &str, v: bool| -> Result<(), String> {
            if v {
                Ok(())
            } else {
                Err(format!(
                    "{key}: shape = {:?} needs `{k}` (its keys: {})",
                    self.shape,
                    ok.join(", ")
                ))
            }
        };
        match self.shape {
            ShapeKind::Box => {
                need("min", self.min.is_some())?;
                need("max", self.max.is_some())?;
                let lo = finite3(&format!("{key}.min"), self.min.unwrap_or_default())?;
                let hi = finite3(&format!("{key}.max"), self.max.unwrap_or_default())?;
                if (0..3).any(|c| lo[c] >= hi[c]) {
                    return Err(format!(
                        "{key}: min = {:?} must be below max = {:?} in every coordinate",
                        self.min.unwrap_or_default(),
                        self.max.unwrap_or_default()
                    ));
                }
            }
            ShapeKind::Cylinder => {
                need("centre", self.centre.is_some())?;
                need("radius", self.radius.is_some())?;
                need("length", self.length.is_some())?;
                finite3(&format!("{key}.centre"), self.centre.unwrap_or_default())?;
                positive(&format!("{key}.radius"), self.radius.unwrap_or(0.0))?;
                positive(&format!("{key}.length"), self.length.unwrap_or(0.0))?;
            }
            ShapeKind::Cone => {
                need("centre", self.centre.is_some())?;
                need("radius", self.radius.is_some())?;
                need("height", self.height.is_some())?;
                finite3(&format!("{key}.centre"), self.centre.unwrap_or_default())?;
                let r = positive(&format!("{key}.radius"), self.radius.unwrap_or(0.0))?;
                positive(&format!("{key}.height"), self.height.unwrap_or(0.0))?;
                let t = self.top_radius.unwrap_or(0.0);
                if !(t.is_finite() && (0.0..=r).contains(&t)) {
                    return Err(format!(
                        "{key}.top_radius = {t}: allowed range is [0, radius = {r}] (a cone \
                         narrowing upwards; 0 for a full cone)"
                    ));
                }
            }
            ShapeKind::Mesh => {
                need("file", self.file.is_some())?;
                if let Some(s) = self.scale {
                    positive(&format!("{key}.scale"), s)?;
                }
                if let Some(o) = self.offset {
                    finite3(&format!("{key}.offset"), o)?;
                }
            }
        }
        Ok(())
    }

    /// The shape in the tank's frame (reads the mesh file of `shape = "mesh"`); `key` names the
    /// entry in messages.
    pub fn shape(&self, key: &str) -> Result<Shape, String> {
        let v = |a: Option<[f64; 3]>| Vec3::from(a.unwrap_or_default());
        Ok(match self.shape {
            ShapeKind::Box => Shape::Box {
                min: v(self.min),
                max: v(self.max),
            },
            ShapeKind::Cylinder => Shape::Cylinder {
                base: v(self.centre),
                axis: self.axis.unwrap_or_default().index(),
                radius: self.radius.unwrap_or(0.0),
                length: self.length.unwrap_or(0.0),
            },
            ShapeKind::Cone => Shape::Cone {
                base: v(self.centre),
                radius: self.radius.unwrap_or(0.0),
                top_radius: self.top_radius.unwrap_or(0.0),
                height: self.height.unwrap_or(0.0),
            },
            ShapeKind::Mesh => {
                let path = self.file.clone().unwrap_or_default();
                let m = crate::mesh::Mesh::read(&path)
                    .map_err(|e| format!("{key}.file = {}: {e}", path.display()))?;
                Shape::Mesh(m.transformed(self.scale.unwrap_or(1.0), v(self.offset)))
            }
        })
    }
}

/// Checks a floor profile `points` (key `particles.tank.floor`) against the tank size.
pub fn validate_floor(points: &[[f64; 2]], size: [f64; 3]) -> Result<(), String> {
    for (i, p) in points.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(format!(
                "particles.tank.floor[{i}] = {p:?}: coordinates must be finite"
            ));
        }
        if p[1] < 0.0 || p[1] >= size[2] {
            return Err(format!(
                "particles.tank.floor[{i}] = {p:?}: the bed height z = {} must lie in [0, tank \
                 height {}) (the tank's bottom is z = 0)",
                p[1], size[2]
            ));
        }
        if i > 0 && p[0] <= points[i - 1][0] {
            return Err(format!(
                "particles.tank.floor[{i}] = {p:?}: x must increase along the profile (previous \
                 point has x = {})",
                points[i - 1][0]
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_interpolates_and_holds_its_ends() {
        let f = Floor::new(&[[1.0, 0.0], [3.0, 1.0], [4.0, 1.0]]);
        assert_eq!(f.at(0.0), 0.0);
        assert_eq!(f.at(2.0), 0.5);
        assert_eq!(f.at(3.5), 1.0);
        assert_eq!(f.at(9.0), 1.0);
        assert_eq!(f.top(), 1.0);
        assert!(!f.is_flat() && Floor::flat().is_flat());
    }

    #[test]
    fn shapes_contain_what_they_should() {
        let c = Shape::Cylinder {
            base: Vec3::new(1.0, 1.0, 0.0),
            axis: 1,
            radius: 0.5,
            length: 2.0,
        };
        assert!(c.contains(&Vec3::new(1.3, 2.9, 0.3)));
        assert!(!c.contains(&Vec3::new(1.3, 3.1, 0.3)));
        assert!(!c.contains(&Vec3::new(1.4, 2.0, 0.4)));
        let k = Shape::Cone {
            base: Vec3::zeros(),
            radius: 2.0,
            top_radius: 1.0,
            height: 1.0,
        };
        assert!(k.contains(&Vec3::new(1.4, 0.0, 0.5)));
        assert!(!k.contains(&Vec3::new(1.6, 0.0, 0.5)));
        assert_eq!(k.bounds().1, Vec3::new(2.0, 2.0, 1.0));
    }

    #[test]
    fn another_shapes_keys_are_refused() {
        let s: SolidConfig =
            toml::from_str("shape = \"box\"\nmin = [0,0,0]\nmax = [1,1,1]\nradius = 2.0").unwrap();
        let e = s.validate("particles.solids[0]").unwrap_err();
        assert!(
            e.contains("particles.solids[0].radius") && e.contains("min, max"),
            "{e}"
        );
        let s: SolidConfig =
            toml::from_str("shape = \"cone\"\ncentre = [0,0,0]\nradius = 1.0").unwrap();
        let e = s.validate("particles.solids[1]").unwrap_err();
        assert!(e.contains("needs `height`"), "{e}");
    }
}
