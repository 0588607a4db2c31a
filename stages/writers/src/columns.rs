//! The columns of a [`DiagnosticsRecord`], in declaration order, shared by the CSV header and the
//! JSON schema of the MCAP `/diagnostics` topic.
//!
//! [`cells`] destructures the record exhaustively, so adding a field to `DiagnosticsRecord`
//! fails to compile here until the field is added to [`COLUMNS`] too; a test checks that the
//! names and their order match what serde writes.

use runup_state::{DiagnosticsRecord, DtLimit};
use std::fmt;

/// The value type of a column, as the JSON schema names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ColumnType {
    /// `f64`: JSON `number`.
    Number,
    /// `u64`: JSON `integer` (non-negative).
    Integer,
    /// [`DtLimit`]: JSON `string`, one of its names.
    DtLimit,
}

/// One column: its name (the record's field name), type and a description for the schema.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Column {
    pub name: &'static str,
    pub ty: ColumnType,
    pub description: &'static str,
}

const fn col(name: &'static str, ty: ColumnType, description: &'static str) -> Column {
    Column {
        name,
        ty,
        description,
    }
}

use ColumnType::{DtLimit as Limit, Integer, Number};

/// Number of fields of a [`DiagnosticsRecord`].
pub(crate) const N_COLUMNS: usize = 22;

/// The record's fields in declaration order.
pub(crate) const COLUMNS: [Column; N_COLUMNS] = [
    col("sim_time", Number, "Simulated time [s]"),
    col("step", Integer, "Steps completed"),
    col("dt", Number, "Last time step [s]"),
    col("dt_limit", Limit, "Condition that limited dt"),
    col("kinetic_energy", Number, "Fluid kinetic energy [J]"),
    col(
        "potential_energy",
        Number,
        "Fluid potential energy relative to the initial state [J]",
    ),
    col("total_energy", Number, "Kinetic plus potential energy [J]"),
    col(
        "wave_speed",
        Number,
        "Average wave speed sqrt(2 KE / M) [m/s]",
    ),
    col("max_speed", Number, "Largest fluid speed [m/s]"),
    col(
        "density_dev_max",
        Number,
        "Largest |rho - rho0| / rho0 over fluid",
    ),
    col(
        "density_dev_mean",
        Number,
        "Mean |rho - rho0| / rho0 over fluid",
    ),
    col("fluid_particles", Integer, "Fluid particles in the domain"),
    col(
        "boundary_particles",
        Integer,
        "Boundary (terrain, wall, piston) particles",
    ),
    col(
        "lost_particles",
        Integer,
        "Particles removed after leaving the domain",
    ),
    col("piston_displacement", Number, "Wave-maker displacement [m]"),
    col("piston_velocity", Number, "Wave-maker velocity [m/s]"),
    col(
        "internal_energy",
        Number,
        "Tait internal energy of fluid and boundary (the fluid only with extrapolated walls) [J]",
    ),
    col(
        "paddle_work",
        Number,
        "Work done by the wave-maker so far [J]",
    ),
    col(
        "dissipated",
        Number,
        "Energy dissipated so far by viscosity, density diffusion, damping zones and extrapolated walls [J]",
    ),
    col(
        "dissipation_rate",
        Number,
        "Dissipation rate (viscosity, density diffusion, extrapolated walls) [W]",
    ),
    col(
        "budget_residual",
        Number,
        "|E(0) + paddle work - dissipated - E(t)| with E = KE + PE + internal [J]",
    ),
    col(
        "fluctuating_kinetic_energy",
        Number,
        "Fluid kinetic energy relative to the mean velocity of each 2h cell (particle-scale noise) [J]",
    ),
];

/// Every value `dt_limit` can take, as written.
pub(crate) const DT_LIMITS: [DtLimit; 4] =
    [DtLimit::Cfl, DtLimit::Force, DtLimit::Viscous, DtLimit::Cap];

/// One value of a record, printed as CSV text by its `Display`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Cell {
    /// Printed with `{}`: the shortest text that parses back to the same bits.
    Float(f64),
    /// A count.
    Int(u64),
    /// A name without commas or quotes.
    Name(&'static str),
}

impl fmt::Display for Cell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cell::Float(x) => write!(f, "{x}"),
            Cell::Int(n) => write!(f, "{n}"),
            Cell::Name(s) => f.write_str(s),
        }
    }
}

/// The record's values in [`COLUMNS`] order.
pub(crate) fn cells(rec: &DiagnosticsRecord) -> [Cell; N_COLUMNS] {
    let DiagnosticsRecord {
        sim_time,
        step,
        dt,
        dt_limit,
        kinetic_energy,
        potential_energy,
        total_energy,
        wave_speed,
        max_speed,
        density_dev_max,
        density_dev_mean,
        fluid_particles,
        boundary_particles,
        lost_particles,
        piston_displacement,
        piston_velocity,
        internal_energy,
        paddle_work,
        dissipated,
        dissipation_rate,
        budget_residual,
        fluctuating_kinetic_energy,
    } = *rec;
    use Cell::{Float, Int, Name};
    [
        Float(sim_time),
        Int(step),
        Float(dt),
        Name(dt_limit.as_str()),
        Float(kinetic_energy),
        Float(potential_energy),
        Float(total_energy),
        Float(wave_speed),
        Float(max_speed),
        Float(density_dev_max),
        Float(density_dev_mean),
        Int(fluid_particles),
        Int(boundary_particles),
        Int(lost_particles),
        Float(piston_displacement),
        Float(piston_velocity),
        Float(internal_energy),
        Float(paddle_work),
        Float(dissipated),
        Float(dissipation_rate),
        Float(budget_residual),
        Float(fluctuating_kinetic_energy),
    ]
}

/// A record with a distinct, awkward value in every field, for tests.
#[cfg(test)]
pub(crate) fn sample_record(i: u64) -> DiagnosticsRecord {
    let t = 0.1 * i as f64;
    DiagnosticsRecord {
        sim_time: t,
        step: 100 * i,
        dt: 1.234_567_890_123_456_7e-5,
        dt_limit: DT_LIMITS[i as usize % DT_LIMITS.len()],
        kinetic_energy: 1.0 / 3.0 + t,
        potential_energy: 6.02214076e23,
        total_energy: 1.0 / 3.0 + t + 6.02214076e23,
        wave_speed: std::f64::consts::PI,
        max_speed: 2.0f64.sqrt(),
        density_dev_max: 5e-324,
        density_dev_mean: -0.0,
        fluid_particles: 1000 + i,
        boundary_particles: 500,
        lost_particles: i,
        piston_displacement: -0.1,
        piston_velocity: 180.0 * t,
        internal_energy: 12.5 + t,
        paddle_work: 1e9 * t,
        dissipated: 0.5e9 * t,
        dissipation_rate: 1e8,
        budget_residual: 1e-3 * t,
        fluctuating_kinetic_energy: 0.25 * t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_follow_the_serde_field_order() {
        // serde_json writes struct fields in declaration order; every column name must appear,
        // in the same order, and there must be no other field.
        let json = serde_json::to_string(&sample_record(1)).unwrap();
        let mut last = 0;
        for c in &COLUMNS {
            let at = json
                .find(&format!("\"{}\":", c.name))
                .unwrap_or_else(|| panic!("field {} missing from {json}", c.name));
            assert!(at >= last, "{} out of order", c.name);
            last = at;
        }
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(value.as_object().unwrap().len(), N_COLUMNS);
    }

    #[test]
    fn cells_match_column_types() {
        for (c, v) in COLUMNS.iter().zip(cells(&sample_record(2))) {
            let ok = matches!(
                (c.ty, v),
                (Number, Cell::Float(_)) | (Integer, Cell::Int(_)) | (Limit, Cell::Name(_))
            );
            assert!(ok, "column {} has type {:?} but value {v:?}", c.name, c.ty);
        }
    }
}
