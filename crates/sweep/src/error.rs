//! The library's one error type. Every refusal of user input is one line: a spec error
//! carries its location (file, line, column, key) as data, an argument error names the
//! argument; [`SweepError::is_usage`] tells the two apart from failures of the machine
//! (I/O, encoding, a thread pool that cannot start).

use std::fmt;
use std::path::PathBuf;

/// Where in a spec file an error is: `file:line:column: key `k`:`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecLocation {
    /// The spec file as given (or a description of a built-in spec).
    pub file: PathBuf,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// The offending key as the user writes it (`body.b`, `member[2].vary`), if known.
    pub key: Option<String>,
}

impl fmt::Display for SpecLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}:", self.file.display(), self.line, self.column)?;
        if let Some(k) = &self.key {
            write!(f, " key `{k}`:")?;
        }
        Ok(())
    }
}

/// Errors of the engine library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A spec that cannot be parsed or planned, located in its file.
    #[error("{location} {message}")]
    Spec {
        /// Where.
        location: SpecLocation,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A bad argument; the message starts with the argument's name.
    #[error("{0}")]
    Usage(String),
    /// A file operation failed (the context names the path).
    #[error("{context}")]
    Io {
        /// What was being done, with the path.
        context: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// Writing Parquet failed.
    #[cfg(feature = "parquet")]
    #[error(transparent)]
    Parquet(#[from] parquet::errors::ParquetError),
    /// Building an Arrow batch failed.
    #[cfg(feature = "parquet")]
    #[error(transparent)]
    Arrow(#[from] arrow_schema::ArrowError),
    /// The build has no Parquet support.
    #[error("this build of kirchhoff has no Parquet support (feature `parquet`)")]
    NoParquet,
    /// A Floquet evaluation failed where the caller needed it to succeed.
    #[error(transparent)]
    Floquet(#[from] kirchhoff_floquet::FloquetError),
    /// An integration failed.
    #[error(transparent)]
    Ode(#[from] kirchhoff_dynamics::ode::OdeError),
    /// The dynamics crate refused a computation.
    #[error(transparent)]
    Dynamics(#[from] kirchhoff_dynamics::DynamicsError),
    /// The thread pool could not be built.
    #[error(transparent)]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// An output could not be written (a full disk, a quota, a vanished folder): the
    /// message names the output's final path once, with the operating system's reason.
    #[error("cannot write '{}': {reason}", path.display())]
    Output {
        /// The output as the user named it.
        path: PathBuf,
        /// Why (the operating system's message).
        reason: String,
    },
    /// Another run holds the output folder's lock.
    #[error(
        "'{}' is in use by another kirchhoff run ({holder}): wait for it to end or write to another folder",
        dir.display()
    )]
    Busy {
        /// The output folder.
        dir: PathBuf,
        /// Who holds it: pid, host, start time, command.
        holder: String,
    },
    /// The caller asked the work to stop ([`crate::Progress::cancelled`]); nothing was
    /// written.
    #[error("interrupted before the outputs were committed: nothing was written")]
    Interrupted,
    /// A worker thread panicked (a bug: please report it).
    #[error("internal error: {0}")]
    Internal(String),
}

impl SweepError {
    /// Whether this is bad input (exit code 2 at the command line) rather than a failure.
    pub fn is_usage(&self) -> bool {
        matches!(self, SweepError::Spec { .. } | SweepError::Usage(_))
    }

    /// A spec error at `(line, column)` of `file`, naming `key` when known.
    pub fn spec(
        file: &std::path::Path,
        (line, column): (usize, usize),
        key: Option<String>,
        message: impl Into<String>,
    ) -> Self {
        SweepError::Spec {
            location: SpecLocation {
                file: file.to_path_buf(),
                line,
                column,
                key,
            },
            message: message.into(),
        }
    }

    /// A file operation error with its context.
    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        SweepError::Io {
            context: context.into(),
            source,
        }
    }
}

/// The operating system's message for `e` without the `(os error N)` suffix.
pub fn os_message(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.rfind(" (os error ") {
        Some(i) if s.ends_with(')') => s[..i].to_string(),
        _ => s,
    }
}

/// A usage error from a message that names the argument.
pub fn usage(msg: impl Into<String>) -> SweepError {
    SweepError::Usage(msg.into())
}

/// Results of the engine library.
pub type Result<T, E = SweepError> = std::result::Result<T, E>;
