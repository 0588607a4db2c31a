//! One scenario of a sweep (its name, settings, scene file and hash) and how its names and
//! values are written.

use std::path::{Path, PathBuf};

/// One scene key and the value it is set to.
pub type Setting = (String, toml::Value);

/// One scenario of a sweep: its folder name, the settings that make it differ from the
/// others, and its scene.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Folder name, made from the settings (stable: the same settings give the same name).
    pub name: String,
    /// The scenario's own settings (its `[[scenario]]` entry and grid point), in order.
    pub settings: Vec<Setting>,
    /// The expanded scene file, `DIR/NAME/scene.toml`.
    pub scene: PathBuf,
    /// The scene's canonical text (what `runup run` hashes).
    pub text: String,
    /// The scene hash of the canonical text ([`runup_scene::scene_hash`]): the `scene_hash` of
    /// its `summary.json`.
    pub hash: u64,
}

impl Scenario {
    /// The scenario's folder.
    pub fn dir(&self) -> &Path {
        self.scene.parent().expect("scene.toml lies in a folder")
    }
    /// Where its run writes (`DIR/NAME/out`).
    pub fn out(&self) -> PathBuf {
        self.dir().join("out")
    }
    /// The settings as `key=value; ...`.
    pub fn settings_text(&self) -> String {
        self.settings
            .iter()
            .map(|(k, v)| format!("{k}={}", value_text(v)))
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// A value as written in a sweep file or table: strings bare, others as TOML.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        v => v.to_string(),
    }
}

/// Keeps the characters a folder name may safely hold; the rest become `-`.
pub(super) fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-=".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect()
}
