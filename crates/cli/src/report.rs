//! The one error formatter of the command line: every error leaves as one line
//! `error: …` on stderr.
//!
//! - The error chain is walked outermost first; a cause whose text the line already
//!   holds is dropped (a wrapper that repeats its source, such as Parquet's
//!   `External: No space left on device`, shows the reason once).
//! - Arguments the library names neutrally ([`SweepError::Argument`]: `spec`,
//!   `figure`, `threads`) are shown as this command line spells them (`SPEC`,
//!   `--figure`, `--threads`).
//! - Control characters (a newline inside a value, an escape sequence) are shown
//!   escaped (`\n`, `\u{1b}`), so whatever the user typed, the message is one line.
//! - clap's own errors are cut to their first line (plus the list of missing
//!   arguments it puts below), with the values it quotes escaped; a missing subcommand
//!   is one line naming the subcommands instead of the whole help.

use crate::UsageError;
use clap::error::{ContextValue, ErrorKind};
use kirchhoff_figures::FigureError;
use kirchhoff_sweep::SweepError;
use kirchhoff_sweep::error::escape;

/// How the command line spells an argument the library names neutrally.
pub fn flag(name: &str) -> String {
    match name {
        "spec" => "SPEC".to_string(),
        // an environment variable (e.g. `KIRCHHOFF_KERNEL`) is named as it is
        n if n.bytes().all(|b| b.is_ascii_uppercase() || b == b'_') => n.to_string(),
        n => format!("--{}", n.replace('_', "-")),
    }
}

/// Whether `e` is bad input (exit code 2) rather than a failure (exit code 1).
pub fn is_usage(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<UsageError>().is_some()
            || c.downcast_ref::<SweepError>()
                .is_some_and(SweepError::is_usage)
            || c.downcast_ref::<FigureError>()
                .is_some_and(FigureError::is_usage)
    })
}

/// The text of one link of the chain.
fn link(c: &(dyn std::error::Error + 'static)) -> String {
    match c.downcast_ref::<SweepError>() {
        Some(SweepError::Argument { name, message }) => format!("{}: {message}", flag(name)),
        _ => c.to_string(),
    }
}

/// The message of `e` on one line, without the `error: ` prefix.
pub fn message(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for c in e.chain() {
        let text = link(c);
        let text = text.trim();
        if text.is_empty() || line.contains(text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(text);
    }
    if line.is_empty() {
        line.push_str("unknown error");
    }
    escape(&line).into_owned()
}

/// Prints `e` as its one line `error: …` on stderr.
pub fn print(e: &anyhow::Error) {
    eprintln!("error: {}", message(e));
}

/// clap's error as one line `error: …` (without a trailing newline).
pub fn clap_line(e: &clap::Error, subcommands: &[String]) -> String {
    if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        return format!(
            "error: no subcommand given: use one of {} (see --help)",
            subcommands.join(", ")
        );
    }
    let mut text = e.to_string();
    // the values clap quotes verbatim: escape their control characters first, so that
    // a newline inside one does not cut the line
    for (_, v) in e.context() {
        let values: Vec<&str> = match v {
            ContextValue::String(s) => vec![s.as_str()],
            ContextValue::Strings(v) => v.iter().map(String::as_str).collect(),
            _ => vec![],
        };
        for s in values {
            if s.chars().any(char::is_control) {
                text = text.replace(s, &escape(s));
            }
        }
    }
    let mut lines = text.lines();
    let mut first = lines
        .next()
        .unwrap_or("error: invalid arguments")
        .to_string();
    // the list clap puts below a trailing ':' (e.g. the missing required arguments)
    if first.ends_with(':') {
        let items: Vec<&str> = lines
            .take_while(|l| !l.trim().is_empty())
            .map(str::trim)
            .collect();
        first = format!("{} {}", first, items.join(", "));
    }
    let first = escape(&first).into_owned();
    if first.starts_with("error:") {
        first
    } else {
        format!("error: {first}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kirchhoff_sweep::error::argument;

    #[test]
    fn chain_is_one_line_without_repeats() {
        let io = std::io::Error::new(std::io::ErrorKind::StorageFull, "No space left on device");
        let e = anyhow::Error::new(SweepError::io("cannot write 'out/t.parquet'", io));
        assert_eq!(
            message(&e),
            "cannot write 'out/t.parquet': No space left on device"
        );
        // a wrapper that repeats its source shows it once
        let io = std::io::Error::other("disk full");
        let e = anyhow::Error::new(io).context("External: disk full");
        assert_eq!(message(&e), "External: disk full");
        let e = anyhow::Error::new(argument("threads", "5000: allowed 0 ..= 4096"));
        assert_eq!(message(&e), "--threads: 5000: allowed 0 ..= 4096");
        assert!(is_usage(&e));
        let e = anyhow::Error::new(argument("spec", "cannot read 'a\nb'"));
        assert_eq!(message(&e), "SPEC: cannot read 'a\\nb'");
        let e = crate::usage("--p: 'x\r\ny'").context("while reading");
        assert_eq!(message(&e), "while reading: --p: 'x\\r\\ny'");
        assert!(is_usage(&e));
        assert!(!is_usage(&anyhow::anyhow!("plain failure")));
    }

    #[test]
    fn regress_figure_errors_keep_their_exit_codes() {
        // a figure's path in a format the figures crate does not draw is bad input (exit
        // code 2, as when the CLI built the message itself); a drawing failure is not
        let path = std::path::Path::new("out/fig.jpg");
        let e: anyhow::Error = kirchhoff_figures::plot::format_of(path, "--plot")
            .unwrap_err()
            .into();
        assert_eq!(
            message(&e),
            "--plot: 'out/fig.jpg' must end in .svg, .png or .pdf"
        );
        assert!(is_usage(&e));
        let e = anyhow::Error::new(FigureError::Plot("backend failed".into()));
        assert_eq!(message(&e), "plot: backend failed");
        assert!(!is_usage(&e));
    }

    #[test]
    fn clap_errors_are_one_line() {
        use clap::{CommandFactory, Parser};
        let subs: Vec<String> = crate::cli::Cli::command()
            .get_subcommands()
            .map(|s| s.get_name().to_string())
            .collect();
        for (args, want) in [
            (
                vec!["kirchhoff"],
                "error: no subcommand given: use one of body, ",
            ),
            (
                vec!["kirchhoff", "body", "--a", "1\n2"],
                "error: invalid value '1\\n2' for '--a <A>'",
            ),
            (
                vec!["kirchhoff", "body", "--x\ty"],
                "error: unexpected argument '--x\\ty' found",
            ),
            (
                vec!["kirchhoff", "integrate", "--p", "1,0,0"],
                "error: the following required arguments were not provided: --l <L>, ",
            ),
        ] {
            let e = crate::cli::Cli::try_parse_from(&args).unwrap_err();
            let line = clap_line(&e, &subs);
            assert!(line.starts_with(want), "{args:?}: {line}");
            assert!(!line.contains('\n'), "{args:?}: {line}");
        }
    }
}
