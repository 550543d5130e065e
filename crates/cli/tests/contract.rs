//! The one-line contract and the limits the tool can honour (issue 11, classes 6 and
//! 10), pinned: every refusal is one line `error: …` naming the argument or spec key,
//! exit code 2, nothing created; documented maxima are refused up front, with the
//! memory they would need, under a 4 GiB address-space limit.

use std::path::Path;
use std::process::{Command, Output};
use std::time::Instant;

mod common;
use common::{BIN, TempDir, run};

/// Asserts a refusal: exit 2, one line `error: …` containing every one of `want`,
/// nothing new in `dir`; returns the line.
#[track_caller]
fn refused(dir: &TempDir, o: &Output, want: &[&str]) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "stderr {err:?}");
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(err.starts_with("error: "), "{err:?}");
    for w in want {
        assert!(err.contains(w), "{err:?} does not contain {w:?}");
    }
    let left: Vec<String> = dir
        .entries()
        .into_iter()
        .filter(|e| !e.ends_with(".toml"))
        .collect();
    assert!(left.is_empty(), "{err:?}: left {left:?}");
    err
}

/// Runs the binary in `dir` under a 4 GiB address-space limit (`ulimit -v`).
fn run_limited(dir: &Path, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 4194304 && exec \"$0\" \"$@\"")
        .arg(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("sh runs")
}

#[test]
fn regress_refusals_are_one_line() {
    let dir = TempDir::new("contract");
    // no subcommand: one line naming them, not the whole help
    let o = run(dir.path(), &[]);
    refused(&dir, &o, &["no subcommand given", "integrate", "--help"]);
    // a newline inside a value is shown escaped
    let o = run(dir.path(), &["body", "--a", "1\n2"]);
    refused(&dir, &o, &["'1\\n2'", "--a"]);
    let o = run(
        dir.path(),
        &["floquet", "--mode", "T_\u{1b}[31mx", "--ratio", "1"],
    );
    refused(&dir, &o, &["--mode", "\\u{1b}[31m"]);
    // tiny numbers in their short form
    let o = run(dir.path(), &["body", "--a", "-1e-300"]);
    let e = refused(&dir, &o, &["--a", "-1e-300"]);
    assert!(e.len() < 100, "{e}");
    // the library's neutral argument names, spelled as the command line does
    let o = run(dir.path(), &["sweep", "missing.toml"]);
    refused(&dir, &o, &["SPEC: cannot read 'missing.toml'"]);
    let o = run(
        dir.path(),
        &[
            "trajectory",
            "--figure",
            "nope",
            "--t-end",
            "1",
            "--out",
            "t.parquet",
        ],
    );
    refused(&dir, &o, &["--figure: unknown figure 'nope'"]);
}

#[test]
fn regress_refusals_create_no_folder() {
    let dir = TempDir::new("contract-dirs");
    std::fs::write(
        dir.path().join("e.toml"),
        "t_end = 1.0\nsamples = 3\nlyapunov = false\n[[member]]\np = \"1,0,0\"\nl = \"0,0,1\"\n",
    )
    .unwrap();
    std::fs::write(dir.path().join("s.toml"), "[ratio]\nexistence = 5\n").unwrap();
    // checked before the folder was made
    let o = run(
        dir.path(),
        &["ensemble", "e.toml", "--out", "new", "--threads", "9999"],
    );
    refused(&dir, &o, &["--threads"]);
    // a level that cannot be made: the levels made before it are removed again
    let long = format!("new/deeper/{}", "x".repeat(300));
    for cmd in ["sweep", "zones"] {
        let o = run(dir.path(), &[cmd, "s.toml", "--out", &long]);
        refused(&dir, &o, &["--out: cannot create folder"]);
    }
    let o = run(dir.path(), &["ensemble", "e.toml", "--out", &long]);
    refused(&dir, &o, &["--out: cannot create folder"]);
}

#[test]
fn regress_spec_comments_are_not_keys() {
    let dir = TempDir::new("contract-comments");
    std::fs::write(
        dir.path().join("e.toml"),
        "# An ensemble (P·P = 4, E = 1.5)\nsamples = 3\n[[member]]\np = \"1,0,0\"\n",
    )
    .unwrap();
    let o = run(dir.path(), &["ensemble", "e.toml", "--out", "o"]);
    let e = refused(
        &dir,
        &o,
        &["e.toml:1:1: key `t_end`: missing field `t_end`"],
    );
    assert!(!e.contains('#'), "{e}");
}

#[test]
fn regress_documented_maxima_are_refused_under_4_gib() {
    let dir = TempDir::new("contract-limits");
    std::fs::write(
        dir.path().join("z.toml"),
        "[ratio]\nexistence = 10000000\nend_points = 1000000\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("e.toml"),
        "t_end = 1.0\nsamples = 10000000\n[[member]]\np = \"1,0,0\"\nl = \"0,0,1\"\n\
         vary = \"l_c\"\ngrid = { linspace = [0.1, 1.0, 100] }\n",
    )
    .unwrap();
    let p = ["--p", "1,0,0", "--l", "0,0.1,1", "--t-end", "1"];
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            [
                &["integrate"],
                &p[..],
                &["--samples", "30000000", "--out", "i.parquet"],
            ]
            .concat(),
            &["--samples: 30000000 samples need ~9.6 GB of memory; at most "],
        ),
        (
            [
                &["integrate"],
                &p[..],
                &["--samples", "100000000", "--out", "i.parquet"],
            ]
            .concat(),
            &["--samples: 100000000 samples need"],
        ),
        (
            [
                &["trajectory"],
                &p[..],
                &[
                    "--samples",
                    "100000000",
                    "--body-frame",
                    "--out",
                    "t.parquet",
                ],
            ]
            .concat(),
            &["--samples:", "GB of memory"],
        ),
        (
            vec![
                "pure",
                "--axis",
                "all",
                "--range",
                "0,1,10000000",
                "--out",
                "p.parquet",
            ],
            &["--range: 30000000 rows need"],
        ),
        (
            vec!["zones", "z.toml", "--out", "z"],
            &["z.toml:2:1: key `ratio.existence`: ", " points need ~"],
        ),
        (
            vec!["ensemble", "e.toml", "--out", "e"],
            &["key `member[0].grid`: 100 members of 10000000 samples"],
        ),
    ];
    for (args, want) in cases {
        let started = Instant::now();
        let o = run_limited(dir.path(), &args);
        refused(&dir, &o, want);
        // refused before any big allocation
        assert!(started.elapsed().as_secs_f64() < 5.0, "{args:?}");
    }
}
