//! Opening the log (metadata, schemas, channels), flushing chunks, finishing it, and the
//! [`OutputSink`] that drives it.

use super::channel::{Channel, Channels, Out};
use super::scene::cloud_template;
use super::schemas::diagnostics_json_schema;
use super::*;
use crate::{OutputSink, WriteError};
use foxglove::messages::{PointCloud, SceneUpdate};
use foxglove::Encode;
use mcap::records::{MessageHeader, Metadata};
use mcap::write::NoSeek;
use runup_state::{
    DiagnosticsRecord, GaugeSample, InundationMaps, LoadSample, ProbeSample, Snapshot,
};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

impl McapLog {
    /// Creates (or truncates) the log at `path`, registers its schemas and channels and writes
    /// the `runup` metadata record.
    pub fn create(path: impl AsRef<Path>, opts: &McapOptions) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path).map_err(|e| WriteError::io(&path, e))?;
        let sync_file = file.try_clone().map_err(|e| WriteError::io(&path, e))?;
        let mut log = Self::open(path, Out::File(BufWriter::new(file)), false, opts)?;
        log.sync_file = Some(sync_file);
        Ok(log)
    }

    /// Writes the log to a stream that cannot seek (stdout, a pipe, a socket): the same
    /// records as a file log, with a chunk closed and flushed after every frame. `name` names
    /// the stream in errors (e.g. `<stdout>`).
    pub fn stream(
        out: Box<dyn Write + Send>,
        name: &str,
        opts: &McapOptions,
    ) -> Result<Self, WriteError> {
        let out = Out::Stream(NoSeek::new(BufWriter::with_capacity(1 << 16, out)));
        Self::open(PathBuf::from(name), out, true, opts)
    }

    fn open(path: PathBuf, out: Out, stream: bool, opts: &McapOptions) -> Result<Self, WriteError> {
        let mcap_err = |source| WriteError::Mcap {
            path: path.clone(),
            source,
        };
        let mut write_options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(opts.compression_threads)
            .disable_seeking(stream)
            .library(format!("runup {}", opts.code_version))
            .chunk_size(Some(
                opts.chunk_size
                    .unwrap_or(mcap::WriteOptions::DEFAULT_CHUNK_SIZE),
            ));
        if opts.level > 0 {
            write_options = write_options.compression_level(opts.level);
        }
        let mut writer = write_options.create(out).map_err(mcap_err)?;
        // Metadata first: a metadata record ends the open chunk, and schemas and channels go
        // into chunks, so written later it would leave a chunk without messages.
        let mut metadata = BTreeMap::from([
            ("scene".to_string(), opts.scene_text.clone()),
            ("code_version".to_string(), opts.code_version.clone()),
            ("log_format".to_string(), LOG_FORMAT_VERSION.to_string()),
        ]);
        if let Some((step, time)) = opts.resumed_from {
            metadata.insert(METADATA_RESUME_STEP.to_string(), step.to_string());
            metadata.insert(METADATA_RESUME_TIME.to_string(), time.to_string());
        }
        writer
            .write_metadata(&Metadata {
                name: METADATA_NAME.to_string(),
                metadata,
            })
            .map_err(mcap_err)?;

        let cloud_schema =
            PointCloud::get_schema().expect("foxglove.PointCloud has a protobuf schema");
        let cloud_schema_id = writer
            .add_schema(
                &cloud_schema.name,
                &cloud_schema.encoding,
                &cloud_schema.data,
            )
            .map_err(mcap_err)?;
        let encoding = PointCloud::get_message_encoding();
        let particles = Channel::add(&mut writer, cloud_schema_id, TOPIC_PARTICLES, &encoding)
            .map_err(mcap_err)?;
        let boundary = Channel::add(&mut writer, cloud_schema_id, TOPIC_BOUNDARY, &encoding)
            .map_err(mcap_err)?;
        let (terrain, wavemaker) = if opts.terrain.is_some() || opts.piston.is_some() {
            let s = SceneUpdate::get_schema().expect("foxglove.SceneUpdate has a schema");
            let id = writer
                .add_schema(&s.name, &s.encoding, &s.data)
                .map_err(mcap_err)?;
            let enc = SceneUpdate::get_message_encoding();
            let mut add = |on: bool, topic| {
                on.then(|| Channel::add(&mut writer, id, topic, &enc))
                    .transpose()
            };
            (
                add(opts.terrain.is_some(), TOPIC_TERRAIN).map_err(mcap_err)?,
                add(opts.piston.is_some(), TOPIC_WAVEMAKER).map_err(mcap_err)?,
            )
        } else {
            (None, None)
        };
        let schema = diagnostics_json_schema().to_string();
        let diagnostics_schema_id = writer
            .add_schema(DIAGNOSTICS_SCHEMA_NAME, "jsonschema", schema.as_bytes())
            .map_err(mcap_err)?;
        let diagnostics = Channel::add(
            &mut writer,
            diagnostics_schema_id,
            TOPIC_DIAGNOSTICS,
            "json",
        )
        .map_err(mcap_err)?;

        Ok(Self {
            path,
            writer: Some(writer),
            sync_file: None,
            ch: Channels {
                particles,
                boundary,
                diagnostics,
                terrain,
                wavemaker,
            },
            cloud: cloud_template(&opts.layout),
            layout: opts.layout.clone(),
            terrain: opts.terrain.clone(),
            piston: opts.piston,
            first_frame_written: false,
            flush_frames: stream,
            gauges: None,
            probes: BTreeMap::new(),
            loads: BTreeMap::new(),
            inundation: None,
            encoded: Vec::new(),
            stats: McapStats::default(),
        })
    }

    /// Ends the current chunk and flushes it to the OS, so that a crash after this loses
    /// nothing written before it. Chunks end on their own at the chunk size; call this only
    /// where that matters (e.g. at a checkpoint), as small chunks compress worse.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        let path = &self.path;
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
        writer.flush().map_err(|source| WriteError::Mcap {
            path: path.clone(),
            source,
        })
    }

    /// Writes the summary section and footer, flushes (and for files fsyncs) the output, and
    /// returns what was written.
    pub fn finish(mut self) -> Result<McapStats, WriteError> {
        self.finish_in_place()?;
        Ok(self.stats)
    }

    /// What was written so far; `bytes` is set once finished.
    pub fn stats(&self) -> McapStats {
        self.stats
    }

    /// The file being written (or the stream's name).
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn finish_in_place(&mut self) -> Result<(), WriteError> {
        let Some(mut writer) = self.writer.take() else {
            return Ok(());
        };
        let path = &self.path;
        writer.finish().map_err(|source| WriteError::Mcap {
            path: path.clone(),
            source,
        })?;
        match writer.into_inner() {
            Out::File(f) => {
                let file = f
                    .into_inner()
                    .map_err(|e| WriteError::io(path, e.into_error()))?;
                file.sync_all().map_err(|e| WriteError::io(path, e))?;
                self.stats.bytes = file.metadata().map_err(|e| WriteError::io(path, e))?.len();
            }
            Out::Stream(mut s) => {
                s.flush().map_err(|e| WriteError::io(path, e))?;
                self.stats.bytes = s.stream_position().map_err(|e| WriteError::io(path, e))?;
            }
        }
        Ok(())
    }

    /// Writes `self.encoded` as one message.
    pub(super) fn write_message(&mut self, header: &MessageHeader) -> Result<(), WriteError> {
        let path = &self.path;
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
        writer
            .write_to_known_channel(header, &self.encoded)
            .map_err(|source| WriteError::Mcap {
                path: path.clone(),
                source,
            })
    }
}

/// `frame` writes `/boundary` and `/terrain` with the first snapshot, then every snapshot to
/// `/particles` and `/wavemaker`; `record` writes `/diagnostics`. `sync` ends the open chunk
/// and syncs the file, so a crash after it loses nothing written before. `finish` is
/// idempotent and leaves the counts in [`McapLog::stats`].
impl OutputSink for McapLog {
    fn frame(&mut self, snap: &Snapshot) -> Result<(), WriteError> {
        if !self.first_frame_written {
            self.write_terrain(snap.time)?;
            self.write_boundary(snap)?;
            // The terrain and the walls are written once and are often much larger than a
            // frame: their buffer goes, and the frames size it again (the built-in scene kept
            // 15 MB here for the whole run).
            self.encoded = Vec::new();
            self.first_frame_written = true;
        }
        self.write_frame(snap)?;
        self.write_wavemaker(snap)?;
        if self.flush_frames {
            self.flush()?;
        }
        Ok(())
    }

    fn record(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        self.write_diagnostics(rec)
    }

    fn gauges(&mut self, g: &GaugeSample) -> Result<(), WriteError> {
        self.write_gauges(g)
    }

    fn probe(&mut self, s: &ProbeSample) -> Result<(), WriteError> {
        self.write_probe(s)
    }

    fn load(&mut self, s: &LoadSample) -> Result<(), WriteError> {
        self.write_load(s)
    }

    fn inundation(&mut self, m: &InundationMaps) -> Result<(), WriteError> {
        self.write_inundation(m)
    }

    /// Ends the open chunk, flushes it to the OS and (for a file) syncs the file's data.
    fn sync(&mut self) -> Result<(), WriteError> {
        self.flush()?;
        match &self.sync_file {
            Some(f) => f.sync_data().map_err(|e| WriteError::io(&self.path, e)),
            None => Ok(()),
        }
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        self.finish_in_place()
    }
}
