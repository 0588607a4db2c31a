//! The JSON topics: diagnostics records, gauge samples, and the per-name probe and loads
//! channels.

use super::channel::{Channel, Named};
use super::schemas::{gauges_json_schema, load_json_schema, probe_json_schema, LOAD_COLUMNS};
use super::*;
use crate::WriteError;
use runup_state::{DiagnosticsRecord, GaugeSample, LoadSample, ProbeSample};

impl McapLog {
    /// Writes one diagnostics record to [`TOPIC_DIAGNOSTICS`] as JSON, at its `sim_time`.
    pub fn write_diagnostics(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        self.encoded.clear();
        serde_json::to_writer(&mut self.encoded, rec).map_err(|source| WriteError::Json {
            path: self.path.clone(),
            source,
        })?;
        let header = self.ch.diagnostics.next_header(rec.sim_time);
        self.write_message(&header)?;
        self.stats.diagnostics += 1;
        Ok(())
    }

    /// Writes one gauge sample to [`TOPIC_GAUGES`] as JSON, at its `sim_time`; the channel and
    /// its JSON schema (one object per gauge name) are registered with the first sample.
    /// A dry gauge's `eta` is written as `null`.
    pub fn write_gauges(&mut self, g: &GaugeSample) -> Result<(), WriteError> {
        let path = self.path.clone();
        let mcap_err = |source| WriteError::Mcap {
            path: path.clone(),
            source,
        };
        if self.gauges.is_none() {
            let schema = gauges_json_schema(g).to_string();
            let writer = self
                .writer
                .as_mut()
                .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
            let id = writer
                .add_schema(GAUGES_SCHEMA_NAME, "jsonschema", schema.as_bytes())
                .map_err(mcap_err)?;
            self.gauges = Some(Channel::add(writer, id, TOPIC_GAUGES, "json").map_err(mcap_err)?);
        }
        let mut obj = serde_json::Map::new();
        obj.insert("sim_time".into(), g.sim_time.into());
        for r in &g.readings {
            obj.insert(
                r.name.clone(),
                serde_json::json!({ "eta": r.eta, "depth": r.depth, "u": r.u, "v": r.v }),
            );
        }
        self.encoded.clear();
        serde_json::to_writer(&mut self.encoded, &obj).map_err(|source| WriteError::Json {
            path: self.path.clone(),
            source,
        })?;
        let mut channel = self.gauges.expect("registered above");
        let header = channel.next_header(g.sim_time);
        self.gauges = Some(channel);
        self.write_message(&header)
    }

    /// Writes one probe sample to `/probes/NAME` ([`TOPIC_PROBES`]) as JSON at its `sim_time`:
    /// `sim_time` and one number per column, `null` where dry. The channel and its JSON schema
    /// (`runup.Probe.NAME`, naming the columns) are registered with the probe's first sample.
    pub fn write_probe(&mut self, s: &ProbeSample) -> Result<(), WriteError> {
        let values = s
            .columns
            .iter()
            .map(String::as_str)
            .zip(s.values.iter().copied());
        self.write_named(
            Named::Probe,
            &s.name,
            s.sim_time,
            || probe_json_schema(s).to_string(),
            values,
        )
    }

    /// Writes one load sample to `/loads/NAME` ([`TOPIC_LOADS`]) as JSON at its `sim_time`:
    /// `sim_time`, `fx`, `fy`, `fz`, `mx`, `my`, `mz` (a non-finite value, which a healthy run
    /// never has, is `null`). The channel and its JSON schema (`runup.Load.NAME`, whose
    /// description names the reference point) are registered with the solid's first sample.
    pub fn write_load(&mut self, s: &LoadSample) -> Result<(), WriteError> {
        let values = LOAD_COLUMNS
            .iter()
            .copied()
            .zip(s.force.iter().chain(&s.moment).copied());
        self.write_named(
            Named::Load,
            &s.name,
            s.sim_time,
            || load_json_schema(s).to_string(),
            values,
        )
    }

    /// Writes `{sim_time, column: value, ...}` (non-finite values as `null`) to the channel of
    /// `name` among the probes' or the loads', registering it and its JSON schema (`schema()`)
    /// with the first sample.
    fn write_named<'a>(
        &mut self,
        kind: Named,
        name: &str,
        sim_time: f64,
        schema: impl FnOnce() -> String,
        values: impl Iterator<Item = (&'a str, f64)>,
    ) -> Result<(), WriteError> {
        let path = self.path.clone();
        let mcap_err = |source| WriteError::Mcap {
            path: path.clone(),
            source,
        };
        let (channels, schema_prefix, topic_prefix) = match kind {
            Named::Probe => (&mut self.probes, PROBE_SCHEMA_PREFIX, TOPIC_PROBES),
            Named::Load => (&mut self.loads, LOAD_SCHEMA_PREFIX, TOPIC_LOADS),
        };
        if !channels.contains_key(name) {
            let writer = self
                .writer
                .as_mut()
                .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
            let id = writer
                .add_schema(
                    &format!("{schema_prefix}{name}"),
                    "jsonschema",
                    schema().as_bytes(),
                )
                .map_err(mcap_err)?;
            let topic = format!("{topic_prefix}{name}");
            let channel = Channel::add(writer, id, &topic, "json").map_err(mcap_err)?;
            channels.insert(name.to_string(), channel);
        }
        let header = channels
            .get_mut(name)
            .expect("registered above")
            .next_header(sim_time);
        let mut obj = serde_json::Map::new();
        obj.insert("sim_time".into(), sim_time.into());
        for (c, v) in values {
            let v = if v.is_finite() {
                serde_json::Value::from(v)
            } else {
                serde_json::Value::Null
            };
            obj.insert(c.into(), v);
        }
        self.encoded.clear();
        serde_json::to_writer(&mut self.encoded, &obj).map_err(|source| WriteError::Json {
            path: self.path.clone(),
            source,
        })?;
        self.write_message(&header)
    }
}
