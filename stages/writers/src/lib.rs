//! Output writers for runup: the diagnostics CSV, the run's MCAP log and the run summary.
//!
//! This crate is one of the pipeline's edges: it is the only stage (with `dem`) that touches the
//! file system. Every writer is synchronous and owns its file; the binary runs them on its writer
//! thread through [`OutputSink`]. Every I/O error is returned as a [`WriteError`] that names the
//! file, never a panic.
//!
//! - [`DiagnosticsCsv`]: one row per [`DiagnosticsRecord`], with
//!   floats printed so that they parse back bit for bit.
//! - [`McapLog`]: chunked, zstd-compressed, indexed MCAP with particles as
//!   `foxglove.PointCloud`, terrain mesh and wave-maker as `foxglove.SceneUpdate` and
//!   diagnostics as JSON messages, log time = simulated time; to a file or a stream.
//! - [`OutputConfig`]: the scene's `[output]` section (point fields, terrain mesh size,
//!   compression, VTU output).
//! - [`VtuSeries`], [`write_vtu`], [`PvdIndex`]: ParaView files (VTU per frame, PVD index);
//!   [`write_csv`]: a frame as CSV.
//! - [`log_info`], [`read_frames`]: read a log back, also one cut short by a crash or with a
//!   damaged chunk; [`run_log_parts`], [`read_run_log`]: a run's log and its resumed parts
//!   read as one.
//! - [`write_summary`]: the run summary as pretty JSON, written atomically.
//! - [`plot`]: PNG figures with an embedded font (headless, no system fonts).
//! - [`GaugesCsv`]: the wave gauges' time series; [`InundationFiles`]: the inundation maps as
//!   ESRI ASCII grids in map coordinates and PNG maps; [`write_report`]: the paper's figures
//!   and `report.md` at the end of a run; [`ProbeCsv`]: one point probe's series;
//!   [`LoadsCsv`]: the pressure force and moment on one fixed solid.
//! - [`CheckpointWriter`], [`read_checkpoint`]: versioned, checksummed, zstd-compressed
//!   checkpoint files written atomically, and their reader.

mod checkpoint;
mod columns;
mod csv;
mod csv_file;
mod error;
mod gauges_csv;
mod loads_csv;
mod mcap_log;
mod mcap_read;
mod output_config;
pub mod plot;
mod points;
mod probes_csv;
pub mod reference;
pub mod render;
mod report;
mod scenery;
mod summary;
mod vtu;

pub use crate::csv::DiagnosticsCsv;
pub use checkpoint::{
    decode_checkpoint, decode_versioned, encode_checkpoint, newest_checkpoint, read_checkpoint,
    read_versioned, write_atomic, write_atomic_gated, write_checkpoint, CheckpointConfig,
    CheckpointError, CheckpointWriter, FORMAT_VERSION, MAGIC, OLDEST_READ_VERSION,
};
pub use error::WriteError;
pub use gauges_csv::{read_gauges_csv, GaugeSeries, GaugesCsv, GAUGES_HEADER};
pub use loads_csv::{
    loads_csv_name, loads_ref_name, read_loads_csv, read_loads_reference, LoadsCsv, LoadsReference,
    LOADS_HEADER,
};
pub use mcap_log::{
    sim_time_nanos, McapLog, McapOptions, McapStats, DIAGNOSTICS_SCHEMA_NAME, FRAME_ID,
    GAUGES_SCHEMA_NAME, INUNDATION_FIELDS, LOAD_SCHEMA_PREFIX, LOG_FORMAT_VERSION, METADATA_NAME,
    METADATA_RESUME_STEP, METADATA_RESUME_TIME, POINT_STRIDE, PROBE_SCHEMA_PREFIX, TOPIC_BOUNDARY,
    TOPIC_DIAGNOSTICS, TOPIC_GAUGES, TOPIC_INUNDATION, TOPIC_LOADS, TOPIC_PARTICLES, TOPIC_PROBES,
    TOPIC_TERRAIN, TOPIC_WAVEMAKER,
};
pub use mcap_read::{
    log_info, read_frames, read_run_log, run_log_parts, Damage, LogInfo, LogMessage, PartInfo,
    ReadError, RunLogInfo, TopicInfo,
};
pub use output_config::OutputConfig;
pub use points::{Column, PointField, PointFrame, PointLayout};
pub use probes_csv::{probe_csv_name, probe_points_name, read_probe_csv, ProbeCsv};
pub use reference::Reference;
pub use report::{
    write_inundation_files, write_report, InundationFiles, InundationStats, ReportInput,
    WrittenReport, CHART_SIZE, INUNDATION_LAYERS, MAP_SIZE,
};
pub use scenery::{PistonBox, TerrainMesh};
pub use summary::write_summary;
pub use vtu::{vtu_name, write_csv, write_vtu, PvdIndex, VtuSeries};

use runup_state::{
    DiagnosticsRecord, GaugeSample, InundationMaps, LoadSample, ProbeSample, Snapshot,
};

/// A destination for the pipeline's outputs, driven by the writer thread.
///
/// `frame` receives particle snapshots (which the pipeline may skip under back-pressure) and
/// `record` every scalar diagnostics record (never skipped). Both default to doing nothing, so a
/// sink implements only what it writes.
///
/// `finish` completes the output (summary sections, flushes, fsync). It is idempotent: a second
/// call does nothing and returns `Ok(())`. Calling `frame` or `record` on a finished sink that
/// writes them returns [`WriteError::Finished`].
pub trait OutputSink: Send {
    /// Writes one particle snapshot.
    fn frame(&mut self, snap: &Snapshot) -> Result<(), WriteError> {
        let _ = snap;
        Ok(())
    }

    /// Writes one diagnostics record.
    fn record(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        let _ = rec;
        Ok(())
    }

    /// Writes one sample of the wave gauges (never skipped).
    fn gauges(&mut self, sample: &GaugeSample) -> Result<(), WriteError> {
        let _ = sample;
        Ok(())
    }

    /// Writes one sample of a point probe (never skipped).
    fn probe(&mut self, sample: &ProbeSample) -> Result<(), WriteError> {
        let _ = sample;
        Ok(())
    }

    /// Writes one sample of the pressure loads on a fixed solid (never skipped).
    fn load(&mut self, sample: &LoadSample) -> Result<(), WriteError> {
        let _ = sample;
        Ok(())
    }

    /// Writes the run's inundation maps (once, at the end).
    fn inundation(&mut self, maps: &InundationMaps) -> Result<(), WriteError> {
        let _ = maps;
        Ok(())
    }

    /// Makes everything written so far durable: ends the MCAP log's open chunk, flushes
    /// buffers to the OS and syncs files to disk. The pipeline calls it at every checkpoint,
    /// before the checkpoint is committed. Defaults to doing nothing (sinks that write each
    /// file whole, streams).
    fn sync(&mut self) -> Result<(), WriteError> {
        Ok(())
    }

    /// Completes the output; idempotent.
    fn finish(&mut self) -> Result<(), WriteError>;
}
