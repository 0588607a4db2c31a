//! Scene section `[output]`: what the MCAP log and the ParaView files carry.

use crate::points::{PointField, PointLayout};
use serde::{Deserialize, Serialize};

/// Scene section `[output]`, owned by the writers. (When frames are taken is `run.frame_interval`.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Per-point fields besides x, y, z: any of "speed", "velocity" (vx, vy, vz), "pressure",
    /// "density", "kind", "id". Default speed, pressure, density, kind.
    pub fields: Vec<PointField>,
    /// Largest number of triangles of the `/terrain` mesh; the DEM is decimated to fit.
    /// 0 writes no `/terrain`. Default 200,000.
    pub terrain_triangles: usize,
    /// Write a ParaView `.vtu` file every this many frames (and keep `particles.pvd`
    /// current); 0 writes none. Default 0.
    pub vtu_every: u64,
    /// zstd level of the MCAP chunks, 1–19. Default 3.
    pub level: u32,
    /// zstd worker threads. 0 (the default) compresses on the writer thread itself, so
    /// compression never competes with the solver's threads for cores.
    pub compression_threads: u32,
    /// Uncompressed MCAP chunk size \[bytes\]. Default 1 MiB.
    pub chunk_size: u64,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            fields: PointLayout::default().fields().to_vec(),
            terrain_triangles: 200_000,
            vtu_every: 0,
            level: 3,
            compression_threads: 0,
            chunk_size: 1 << 20,
        }
    }
}

impl OutputConfig {
    /// The point layout of the chosen fields.
    pub fn layout(&self) -> PointLayout {
        PointLayout::new(&self.fields)
    }

    /// Checks ranges; the message names the key and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=19).contains(&self.level) {
            return Err(format!(
                "output.level = {}: allowed range is [1, 19]",
                self.level
            ));
        }
        if self.chunk_size < 4096 {
            return Err(format!(
                "output.chunk_size = {}: allowed range is 4096 bytes or more",
                self.chunk_size
            ));
        }
        for (i, f) in self.fields.iter().enumerate() {
            if self.fields[..i].contains(f) {
                return Err(format!("output.fields: \"{}\" is listed twice", f.as_str()));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_errors() {
        let c: OutputConfig = toml_like("");
        assert_eq!(c, OutputConfig::default());
        assert_eq!(c.layout().stride(), 25);
        let c: OutputConfig = toml_like(r#"{"fields": ["id", "velocity"]}"#);
        assert_eq!(c.layout().stride(), 12 + 12 + 4);
        let mut bad = OutputConfig {
            level: 0,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().contains("output.level"));
        bad = OutputConfig {
            fields: vec![PointField::Id, PointField::Id],
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().contains("twice"));
        let err = serde_json::from_str::<OutputConfig>(r#"{"fields": ["sped"]}"#).unwrap_err();
        assert!(err.to_string().contains("sped"), "{err}");
    }

    fn toml_like(json: &str) -> OutputConfig {
        serde_json::from_str(if json.is_empty() { "{}" } else { json }).unwrap()
    }
}
