//! JSON Schemas (draft 2020-12) of the JSON topics: diagnostics, gauges, probes and loads.

use super::*;
use crate::columns::{ColumnType, COLUMNS, DT_LIMITS};
#[cfg(doc)]
use runup_state::DiagnosticsRecord;
use runup_state::{GaugeSample, LoadSample, ProbeSample};

/// JSON Schema (draft 2020-12) of a serialized [`DiagnosticsRecord`]: an object with every
/// field required and typed.
///
/// serde_json writes non-finite floats as `null`; such a record does not match the schema (kept
/// `number` so that plotting tools accept it).
pub(super) fn diagnostics_json_schema() -> serde_json::Value {
    let properties: serde_json::Map<String, serde_json::Value> = COLUMNS
        .iter()
        .map(|c| {
            let ty = match c.ty {
                ColumnType::Number => serde_json::json!({ "type": "number" }),
                ColumnType::Integer => serde_json::json!({ "type": "integer", "minimum": 0 }),
                ColumnType::DtLimit => serde_json::json!({
                    "type": "string",
                    "enum": DT_LIMITS.map(|l| l.as_str()),
                }),
            };
            let mut ty = ty;
            ty["description"] = c.description.into();
            (c.name.to_string(), ty)
        })
        .collect();
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": DIAGNOSTICS_SCHEMA_NAME,
        "description": "Scalar diagnostics of a runup run at one instant",
        "type": "object",
        "properties": properties,
        "required": COLUMNS.map(|c| c.name),
        "additionalProperties": false,
    })
}

/// JSON Schema of a `/gauges` message of these gauges: `sim_time` and one object per gauge.
pub(super) fn gauges_json_schema(g: &GaugeSample) -> serde_json::Value {
    let reading = serde_json::json!({
        "type": "object",
        "properties": {
            "eta": { "type": ["number", "null"], "description": "Free-surface elevation [m]; null when dry" },
            "depth": { "type": "number", "description": "Water depth above the bed [m]" },
            "u": { "type": "number", "description": "Depth-averaged velocity, east [m/s]" },
            "v": { "type": "number", "description": "Depth-averaged velocity, north [m/s]" },
        },
        "required": ["eta", "depth", "u", "v"],
        "additionalProperties": false,
    });
    let mut properties = serde_json::Map::new();
    properties.insert(
        "sim_time".into(),
        serde_json::json!({ "type": "number", "description": "Simulated time [s]" }),
    );
    let mut required = vec![serde_json::Value::from("sim_time")];
    for r in &g.readings {
        properties.insert(r.name.clone(), reading.clone());
        required.push(r.name.clone().into());
    }
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": GAUGES_SCHEMA_NAME,
        "description": "Wave gauges of a runup run at one instant",
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
}

/// JSON Schema of a probe's `/probes/NAME` messages: `sim_time` and its columns, each a number
/// or null (dry).
pub(super) fn probe_json_schema(s: &ProbeSample) -> serde_json::Value {
    let mut properties = serde_json::Map::new();
    properties.insert(
        "sim_time".into(),
        serde_json::json!({ "type": "number", "description": "Simulated time [s]" }),
    );
    let mut required = vec![serde_json::Value::from("sim_time")];
    for c in s.columns.iter() {
        let unit = match c.as_str() {
            "p" => "Pressure [Pa]",
            "vx" | "vy" | "vz" => "Velocity component [m/s]",
            _ => "Free-surface elevation [m] at the line's point of this index",
        };
        properties.insert(
            c.clone(),
            serde_json::json!({ "type": ["number", "null"], "description": format!("{unit}; null when dry") }),
        );
        required.push(c.clone().into());
    }
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": format!("{PROBE_SCHEMA_PREFIX}{}", s.name),
        "description": "A point probe of a runup run at one instant",
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
}

/// The loads' columns after `sim_time`, in the order of `force` then `moment`.
pub(super) const LOAD_COLUMNS: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];

/// JSON Schema of a solid's `/loads/NAME` messages: `sim_time` and the six components; the
/// description names the reference point of the moments.
pub(super) fn load_json_schema(s: &LoadSample) -> serde_json::Value {
    let mut properties = serde_json::Map::new();
    properties.insert(
        "sim_time".into(),
        serde_json::json!({ "type": "number", "description": "Simulated time [s]" }),
    );
    let mut required = vec![serde_json::Value::from("sim_time")];
    for c in LOAD_COLUMNS {
        let axis = &c[1..];
        let what = if c.starts_with('f') {
            format!("Pressure force on the solid along {axis} [N; 2D scenes: N/m]")
        } else {
            format!(
                "Moment of the pressure force about {axis} through the reference point                  [N m; 2D scenes: N m/m]"
            )
        };
        properties.insert(
            c.into(),
            serde_json::json!({ "type": ["number", "null"], "description": what }),
        );
        required.push(c.into());
    }
    let r = s.reference;
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": format!("{LOAD_SCHEMA_PREFIX}{}", s.name),
        "description": format!(
            "The water's pressure force and moment on the fixed solid {} at one instant              (pressure only, no viscous shear); moments about its reference point, the              area-weighted centroid of its faces, ({}, {}, {}) m (also in loads_{}_ref.csv)",
            s.name, r[0], r[1], r[2], s.name
        ),
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
}
