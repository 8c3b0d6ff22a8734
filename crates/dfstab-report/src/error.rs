//! The one error type of the crate: what failed, naming the file, the figure or the analysis.

/// An error of the report writer. Its text names the file, folder or figure concerned; an
/// analysis error is the library's own ([`dfstab::Error`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An analysis failed (a bad parameter, a solver that did not converge).
    #[error(transparent)]
    Analysis(#[from] dfstab::Error),
    /// A file or folder could not be inspected, created, written, moved or removed.
    #[error("{what}")]
    Io {
        /// What was being done, naming the path (`cannot write report/index.html`).
        what: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An output path that is not written: a folder holding files that are not report files, a
    /// directory where a file goes, a link to nothing.
    #[error("{0}")]
    Refused(String),
    /// An interrupt (a signal, or the caller's stop flag) stopped the work before the output was
    /// complete; nothing was put in place.
    #[error("{0}")]
    Interrupted(String),
    /// A figure could not be drawn or encoded.
    #[error("figure {figure}: {message}")]
    Figure {
        /// The figure's id (its file stem).
        figure: String,
        /// What went wrong.
        message: String,
    },
    /// A document could not be serialized.
    #[error("cannot serialize {what}")]
    Serialize {
        /// The kind of document (`JSON`, `CSV`).
        what: &'static str,
        /// The serializer's message.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl Error {
    /// An I/O error while doing `what` (a sentence naming the path).
    pub fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            what: what.into(),
            source,
        }
    }
}

/// The result of this crate's functions.
pub type Result<T, E = Error> = std::result::Result<T, E>;
