//! The library's one error type. Every refusal of user input is one line: a spec error
//! carries its location (file, line, column, key) as data, an argument error names the
//! argument; [`SweepError::is_usage`] tells the two apart from failures of the machine
//! (I/O, encoding, a thread pool that cannot start).
//!
//! Messages are one line whatever the input: user values are shown with their control
//! characters escaped ([`escape`]), and numbers in their shortest round-trip form
//! ([`Num`]: `1e-300`, not three hundred decimals).

use std::borrow::Cow;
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
        let file = self.file.display().to_string();
        write!(f, "{}:{}:{}:", escape(&file), self.line, self.column)?;
        if let Some(k) = &self.key {
            write!(f, " key `{}`:", escape(k))?;
        }
        Ok(())
    }
}

/// Errors of the engine library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A spec that cannot be parsed or planned, located in its file.
    #[error("{location} {}", escape(message))]
    Spec {
        /// Where.
        location: SpecLocation,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A bad argument; the message starts with the argument's name.
    #[error("{}", escape(.0))]
    Usage(String),
    /// A bad value of an argument the caller supplies (a spec file, a figure preset, a
    /// thread count), named neutrally: a front end shows `name` its own way (the command
    /// line as `SPEC`, `--figure`, `--threads`).
    #[error("{name}: {}", escape(message))]
    Argument {
        /// The argument, e.g. `spec`, `figure`, `threads`.
        name: &'static str,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A file operation failed: the context names the path, the source says why (shown
    /// once, by whoever prints the error chain).
    #[error("{}", escape(context))]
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
    #[error("internal error: {}", escape(.0))]
    Internal(String),
}

impl SweepError {
    /// Whether this is bad input (exit code 2 at the command line) rather than a failure.
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            SweepError::Spec { .. } | SweepError::Usage(_) | SweepError::Argument { .. }
        )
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

    /// This error, met while writing the table at `path`: a Parquet error that is an I/O
    /// failure underneath (a full disk, a lost mount) becomes an [`SweepError::Io`]
    /// naming the path once (Parquet's own message, `External: …`, only repeats its
    /// source); every other error is returned as it is.
    #[cfg(feature = "parquet")]
    pub fn while_writing(self, path: &std::path::Path) -> Self {
        match self {
            SweepError::Parquet(parquet::errors::ParquetError::External(b)) => {
                match b.downcast::<std::io::Error>() {
                    Ok(io) => SweepError::io(format!("cannot write '{}'", path.display()), *io),
                    Err(b) => SweepError::Parquet(parquet::errors::ParquetError::External(b)),
                }
            }
            e => e,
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

/// A bad value of the argument `name` (see [`SweepError::Argument`]).
pub fn argument(name: &'static str, msg: impl Into<String>) -> SweepError {
    SweepError::Argument {
        name,
        message: msg.into(),
    }
}

/// `s` with its control characters escaped (`\n`, `\r`, `\t`, `\u{1b}`, …) so that a
/// message quoting it stays on one line; borrowed when there is nothing to escape.
pub fn escape(s: &str) -> Cow<'_, str> {
    if !s.chars().any(char::is_control) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

/// A number as messages show it: its shortest round-trip form, in scientific notation
/// when it is very small or very large (`0.8`, `-2`, `1e-300`, `1.7e308`, `NaN`, `inf`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-4..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// A usage error from a message that names the argument.
pub fn usage(msg: impl Into<String>) -> SweepError {
    SweepError::Usage(msg.into())
}

/// Results of the engine library.
pub type Result<T, E = SweepError> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_round_trip() {
        for (v, shown) in [
            (0.8, "0.8"),
            (-2.0, "-2"),
            (0.0, "0"),
            (-0.0, "-0"),
            (1e-300, "1e-300"),
            (-1e-300, "-1e-300"),
            (1.7e308, "1.7e308"),
            (123456.5, "123456.5"),
            (5e-324, "5e-324"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(Num(v).to_string(), shown);
        }
        for v in [
            0.1 + 0.2,
            1e-5 / 3.0,
            2.0f64.sqrt() * 1e20,
            f64::MIN_POSITIVE,
        ] {
            assert_eq!(Num(v).to_string().parse::<f64>().unwrap(), v);
        }
    }

    #[cfg(feature = "parquet")]
    #[test]
    fn write_failures_name_the_path_once() {
        let full = std::io::Error::from_raw_os_error(28);
        let reason = full.to_string();
        let e = SweepError::from(parquet::errors::ParquetError::External(Box::new(full)))
            .while_writing(std::path::Path::new("out/t.parquet"));
        assert_eq!(e.to_string(), "cannot write 'out/t.parquet'");
        let source = std::error::Error::source(&e).unwrap().to_string();
        assert_eq!(source, reason);
    }

    #[test]
    fn messages_stay_on_one_line() {
        assert_eq!(escape("a\nb\tc\r\u{1b}[0m"), "a\\nb\\tc\\r\\u{1b}[0m");
        assert!(matches!(escape("plain · ü"), Cow::Borrowed(_)));
        let e = SweepError::spec(
            std::path::Path::new("we\nird.toml"),
            (1, 2),
            Some("na\nme".into()),
            "value 'x\ny' is bad",
        );
        assert_eq!(
            e.to_string(),
            "we\\nird.toml:1:2: key `na\\nme`: value 'x\\ny' is bad"
        );
        assert_eq!(usage("--p: 'a\nb'").to_string(), "--p: 'a\\nb'");
        assert_eq!(
            argument("threads", "5000\n").to_string(),
            "threads: 5000\\n"
        );
    }
}
