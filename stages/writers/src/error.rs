//! The error type of every writer.

use std::path::PathBuf;

/// An error while writing an output file. Every variant names the file.
///
/// The message says which file and what failed; the underlying cause is the error's
/// [`source`](std::error::Error::source) (print the chain, e.g. with `anyhow`'s `{:#}`).
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// Creating, writing, flushing, syncing or renaming a file failed.
    #[error("cannot write {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP writer failed (this includes I/O errors below it).
    #[error("cannot write MCAP log {}", path.display())]
    Mcap {
        /// The MCAP file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: mcap::McapError,
    },
    /// A value could not be serialized to JSON.
    #[error("cannot serialize JSON for {}", path.display())]
    Json {
        /// The file the JSON was for.
        path: PathBuf,
        /// The cause.
        #[source]
        source: serde_json::Error,
    },
    /// A protobuf message could not be encoded.
    #[error("cannot encode a protobuf message for {}", path.display())]
    Protobuf {
        /// The file the message was for.
        path: PathBuf,
        /// The cause.
        #[source]
        source: <foxglove::messages::PointCloud as foxglove::Encode>::Error,
    },
    /// A file was written in full but not put in place, because what it must wait for (the
    /// log's sync, for a checkpoint) failed; the temporary file was removed.
    #[error("{} not committed: {reason}", path.display())]
    NotCommitted {
        /// The file that was not put in place.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A frame or record was written after the sink was finished.
    #[error("{} is already finished", path.display())]
    Finished {
        /// The file.
        path: PathBuf,
    },
}

impl WriteError {
    /// Wraps an I/O error with the file it concerns.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }

    /// The file the error concerns.
    pub fn path(&self) -> &std::path::Path {
        match self {
            Self::Io { path, .. }
            | Self::Mcap { path, .. }
            | Self::Json { path, .. }
            | Self::Protobuf { path, .. }
            | Self::NotCommitted { path, .. }
            | Self::Finished { path } => path,
        }
    }
}
