//! The message contract, checked systematically (issue 27, items 11 and 12): a table of
//! bad values for every numeric argument of every subcommand (out of range, NaN, ±inf,
//! negative, not a number, empty, too large for its type), each run in a fresh folder
//! holding small specs. Asserted for every run: exit code 2, exactly one line on stderr,
//! the line names the argument (as a whole word: `--ds` is not named by `--ds-max`), and
//! nothing was written. All failures are collected and listed at once, with counts by
//! kind. Beside the table: the flag combinations that used to be accepted and ignored,
//! and the messages the probe of issue 27 found wrong, one by one.
//!
//! Related: `fuzz_cli.rs` (random mutations: no panic, one line, nothing created) and
//! `contract.rs` (one-line form, limits under a memory cap); this file adds the
//! argument's name to what is asserted, over the whole argument surface.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

mod common;
use common::{BIN, TempDir};

/// The specs every run finds in its folder.
const SPECS: &[(&str, &str)] = &[
    ("sweep.toml", include_str!("fuzz/sweep.toml")),
    ("zones.toml", include_str!("fuzz/zones.toml")),
    ("ensemble.toml", include_str!("fuzz/ensemble.toml")),
    (
        "atlas.toml",
        "name = \"atlas-small\"\n[ratio]\nexistence = 20\n[atlas]\nb_over_a = { values = [0.8] }\n",
    ),
];

/// Bad values of an argument that must be a finite number > 0.
const POS: &[&str] = &["0", "-0", "-1", "nan", "inf", "-inf", "1e400", "x", ""];
/// Bad values of an argument that must be finite (any sign).
const FINITE: &[&str] = &["nan", "inf", "-inf", "1e400", "x", ""];
/// Bad values of a semiaxis or a density (a finite number in `[1e-30, 1e30]`).
const BODY: &[&str] = &[
    "0", "-0", "-1", "nan", "inf", "-inf", "1e400", "1e-31", "1e31", "x", "",
];
/// Bad values of an integration tolerance.
const RTOL: &[&str] = &["0", "-1e-10", "1", "1e-20", "nan", "inf", "x", ""];
/// Bad values of any count (a non-negative integer).
const COUNT: &[&str] = &["-1", "x", "1.5", "", "18446744073709551616", "nan"];
/// Bad values of a vector `x,y,z`.
const VEC3: &[&str] = &[
    "nan,0,0",
    "inf,0,0",
    "1,0",
    "1,0,0,0",
    "x,0,0",
    "",
    "1e400,0,0",
];
/// Bad values of a section or a plane `COORDINATE=VALUE`.
const PLANE: &[&str] = &["p_a=nan", "p_a=inf", "p_a=x", "p_d=0", "p_a", ""];
/// Bad values of a shard selection.
const SHARD: &[&str] = &["-1", "x", "2", "1-0", "", "0,,1"];

/// The body flags, shared by the subcommands that take an ellipsoid.
const BODY_FLAGS: &[&str] = &["--a", "--b", "--c", "--rho-s", "--rho-f"];

/// One row of the table: a valid command line, and arguments with their bad values.
struct Row {
    base: &'static [&'static str],
    args: Vec<(&'static str, Vec<&'static str>)>,
    body: bool,
}

fn row(base: &'static [&'static str], args: &[(&'static str, &[&'static str])], body: bool) -> Row {
    Row {
        base,
        args: args.iter().map(|(a, v)| (*a, v.to_vec())).collect(),
        body,
    }
}

/// `v` and `extra` as one list.
fn with(v: &[&'static str], extra: &[&'static str]) -> Vec<&'static str> {
    [v, extra].concat()
}

/// The table: every subcommand, every argument that takes a number (and the other
/// typed ones: vectors, planes, shard selections).
fn table() -> Vec<Row> {
    let samples = with(COUNT, &["0", "1"]);
    let threads = with(COUNT, &["4097"]);
    let shards = with(COUNT, &["0", "1000001"]);
    let segments = with(COUNT, &["0", "201"]);
    let max_points = with(COUNT, &["0", "1"]);
    let positive_count = with(COUNT, &["0"]);
    let edge = with(FINITE, &["0", "0.5", "-0.1", "1"]);
    vec![
        row(&["body"], &[], true),
        row(
            &[
                "integrate",
                "--p",
                "1,0,0",
                "--l",
                "0,0,1",
                "--t-end",
                "1",
                "--samples",
                "3",
                "--out",
                "i.parquet",
            ],
            &[
                ("--p", VEC3),
                ("--l", VEC3),
                ("--t-end", POS),
                ("--rtol", RTOL),
                ("--samples", &samples),
            ],
            true,
        ),
        row(
            &["floquet", "--mode", "T_c", "--ratio", "1"],
            &[("--ratio", POS), ("--energy", POS), ("--rtol", RTOL)],
            true,
        ),
        row(
            &["pure", "--axis", "a", "--ratio", "1"],
            &[("--ratio", FINITE), ("--p", POS)],
            true,
        ),
        row(
            &[
                "pure",
                "--axis",
                "a",
                "--range",
                "0,1,3",
                "--out",
                "p.parquet",
            ],
            &[
                (
                    "--range",
                    &[
                        "0,1", "1,0,3", "0,1,1", "0,nan,3", "0,inf,3", "x,1,3", "0,1,-1", "0,1,x",
                        "",
                    ],
                ),
                ("--p", POS),
            ],
            false,
        ),
        row(
            &["sweep", "sweep.toml", "--out", "s"],
            &[("--threads", &threads)],
            false,
        ),
        row(
            &[
                "sweep",
                "sweep.toml",
                "--out",
                "s",
                "--shards",
                "2",
                "--shard",
                "0",
            ],
            &[("--shards", &shards), ("--shard", SHARD)],
            false,
        ),
        row(
            &["zones", "zones.toml", "--out", "z"],
            &[("--threads", &threads)],
            false,
        ),
        row(
            &["atlas", "atlas.toml", "--out", "a"],
            &[("--threads", &threads)],
            false,
        ),
        row(
            &[
                "atlas",
                "atlas.toml",
                "--out",
                "a",
                "--shards",
                "2",
                "--shard",
                "0",
            ],
            &[("--shards", &shards), ("--shard", SHARD)],
            false,
        ),
        row(
            &[
                "trajectory",
                "--p",
                "1,0,0",
                "--l",
                "0,0,1",
                "--t-end",
                "1",
                "--samples",
                "3",
                "--out",
                "t.parquet",
            ],
            &[
                ("--p", VEC3),
                ("--l", VEC3),
                ("--t-end", POS),
                ("--rtol", RTOL),
                ("--samples", &samples),
            ],
            true,
        ),
        row(
            // the paper's Figure zone7fol, dark grey (see `kirchhoff ic --help`)
            &[
                "ic",
                "--pp",
                "446.3902",
                "--energy",
                "85.6795",
                "--lp",
                "0",
                "--p",
                "0,-?,0",
                "--l",
                "+?,0,0.02",
            ],
            &[
                ("--pp", FINITE),
                ("--energy", FINITE),
                ("--lp", FINITE),
                ("--p", &["nan,?,0", "1,0", "x,?,0", "", "inf,-?,0"]),
            ],
            true,
        ),
        row(
            &["ensemble", "ensemble.toml", "--out", "e"],
            &[("--threads", &threads)],
            false,
        ),
        row(
            &[
                "ensemble",
                "ensemble.toml",
                "--out",
                "e",
                "--shards",
                "2",
                "--shard",
                "0",
            ],
            &[("--shards", &shards), ("--shard", SHARD)],
            false,
        ),
        row(
            &[
                "poincare",
                "--p",
                "1,0,0",
                "--l",
                "0,0.1,1",
                "--t-end",
                "1",
                "--plane",
                "l_a=0",
                "--out",
                "c.parquet",
            ],
            &[
                ("--p", VEC3),
                ("--l", VEC3),
                ("--t-end", POS),
                ("--rtol", RTOL),
                ("--plane", PLANE),
            ],
            true,
        ),
        row(
            &["lyapunov", "--p", "1,0,0", "--l", "0,0.1,1", "--t-end", "1"],
            &[
                ("--p", VEC3),
                ("--l", VEC3),
                ("--t-end", POS),
                ("--interval", POS),
                ("--rtol", RTOL),
            ],
            true,
        ),
        row(
            &[
                "orbit",
                "find",
                "--p",
                "1,0,0",
                "--l",
                "0,0.1,1",
                "--section",
                "l_a=0",
            ],
            &[
                ("--p", VEC3),
                ("--l", VEC3),
                ("--section", PLANE),
                ("--period", POS),
                ("--returns", &positive_count),
                ("--pp", POS),
                ("--energy", POS),
                ("--lp", FINITE),
                ("--rtol", &with(RTOL, &["1e-5"])),
                ("--max-iterations", &positive_count),
            ],
            true,
        ),
        row(
            &[
                "orbit",
                "continue",
                "--from-mode",
                "T_c",
                "--max-points",
                "2",
            ],
            &[
                ("--r", POS),
                ("--segments", &segments),
                ("--ds", &with(POS, &["1e300"])),
                ("--ds-max", POS),
                ("--max-points", &max_points),
                ("--r-min", &with(FINITE, &["-1"])),
                ("--r-max", &with(FINITE, &["-1", "0"])),
                ("--rtol", &with(RTOL, &["1e-5"])),
            ],
            true,
        ),
        row(
            &[
                "orbit",
                "continue",
                "--from-mode",
                "T_c",
                "--at-boundary",
                "2.27",
                "--max-points",
                "2",
            ],
            &[("--at-boundary", POS)],
            false,
        ),
        row(
            &["orbits", "zones.toml", "--out", "o"],
            &[
                ("--segments", &segments),
                ("--max-points", &max_points),
                ("--edge", &edge),
            ],
            false,
        ),
        row(
            &["slurm", "sweep.toml", "--shards", "2", "--out", "s"],
            &[
                ("--shards", &with(COUNT, &["0", "1002"])),
                ("--array-parallelism", &with(COUNT, &["0", "1002"])),
                ("--cpus-per-task", &with(COUNT, &["0", "4097"])),
                ("--time", &["x", "-1", "00:04:59", "1:99", ""]),
            ],
            false,
        ),
    ]
}

/// Whether `line` names `arg` as a whole word: `--ds` in `--ds:` or `'--ds <DS>'`, not
/// in `--ds-max`.
fn names(line: &str, arg: &str) -> bool {
    line.match_indices(arg).any(|(k, _)| {
        let next = line[k + arg.len()..].chars().next();
        !next.is_some_and(|c| c.is_alphanumeric() || c == '-' || c == '_')
    })
}

/// Every path under `dir`, relative, sorted.
fn tree(dir: &Path) -> Vec<String> {
    let mut out = vec![];
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            out.push(p.strip_prefix(dir).unwrap().display().to_string());
            if p.is_dir() && !p.is_symlink() {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The binary under test; `MESSAGES_BIN` runs the table on another build (to count what
/// an older one got wrong).
fn bin() -> std::path::PathBuf {
    std::env::var_os("MESSAGES_BIN").map_or_else(|| BIN.into(), Into::into)
}

/// A folder holding the specs.
fn folder(tag: &str) -> TempDir {
    let dir = TempDir::new(tag);
    for (name, text) in SPECS {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    dir
}

/// Runs `args` in a fresh folder; a bad value that is accepted by mistake could start a
/// long computation: it is stopped after a generous bound and reported.
fn run_fresh(args: &[String]) -> (Option<i32>, String, bool) {
    let dir = folder("messages");
    let before = tree(dir.path());
    let err_path = dir.path().join(".stderr");
    let mut child = Command::new(bin())
        .args(args)
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let stderr = String::from_utf8_lossy(&std::fs::read(&err_path).unwrap()).into_owned();
    std::fs::remove_file(&err_path).unwrap();
    let unchanged = tree(dir.path()) == before;
    (status.and_then(|s| s.code()), stderr, unchanged)
}

/// What broke the contract in one run, if anything (the kind, for the counts).
fn verdict(args: &[String], arg: &str) -> Option<(&'static str, String)> {
    let (code, err, unchanged) = run_fresh(args);
    let line = err.trim_end();
    let fail = |kind: &'static str| Some((kind, format!("{args:?}: {kind}: {err:?}")));
    match code {
        None => fail("not refused (still running after 60 s)"),
        Some(2) => {
            if err.lines().count() != 1 || !err.starts_with("error: ") {
                fail("not one line")
            } else if !names(line, arg) {
                fail("does not name the argument")
            } else if !unchanged {
                fail("wrote files")
            } else {
                None
            }
        }
        Some(0) => fail("accepted (exit 0)"),
        Some(_) => fail("wrong exit code"),
    }
}

/// The cases of the table: `(command line, the argument it must name)`.
fn cases() -> Vec<(Vec<String>, &'static str)> {
    let mut out = vec![];
    for r in table() {
        let mut args = r.args.clone();
        if r.body {
            args.extend(BODY_FLAGS.iter().map(|f| (*f, BODY.to_vec())));
        }
        for (arg, bad) in args {
            for v in bad {
                let mut line: Vec<String> = r.base.iter().map(|s| s.to_string()).collect();
                match line.iter().position(|a| a == arg) {
                    Some(k) => line[k + 1] = v.to_string(),
                    None => line.extend([arg.to_string(), v.to_string()]),
                }
                out.push((line, arg));
            }
        }
    }
    out
}

/// Runs `cases` on two threads; returns the failures.
fn check_all(cases: &[(Vec<String>, &'static str)]) -> Vec<(&'static str, String)> {
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(vec![]);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some((args, arg)) = cases.get(k) else {
                        break;
                    };
                    if let Some(f) = verdict(args, arg) {
                        failures.lock().unwrap().push(f);
                    }
                }
            });
        }
    });
    let mut f = failures.into_inner().unwrap();
    f.sort();
    f
}

/// Asserts that no case failed, listing the failures with counts by kind.
#[track_caller]
fn assert_none(total: usize, failures: &[(&'static str, String)]) {
    let mut kinds: Vec<(&str, usize)> = vec![];
    for (k, _) in failures {
        match kinds.iter_mut().find(|(n, _)| n == k) {
            Some(e) => e.1 += 1,
            None => kinds.push((k, 1)),
        }
    }
    eprintln!(
        "{total} bad inputs: {} broke the contract {kinds:?}",
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} of {total} bad inputs broke the contract {kinds:?}:\n{}",
        failures.len(),
        failures
            .iter()
            .map(|(_, m)| m.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
}

#[test]
fn prop_every_bad_number_is_refused_naming_its_argument() {
    let cases = cases();
    // the table covers every subcommand that takes a number
    for cmd in [
        "body",
        "integrate",
        "floquet",
        "pure",
        "sweep",
        "zones",
        "atlas",
        "trajectory",
        "ic",
        "ensemble",
        "poincare",
        "lyapunov",
        "orbit",
        "orbits",
        "slurm",
    ] {
        assert!(cases.iter().any(|(a, _)| a[0] == cmd), "{cmd}");
    }
    let failures = check_all(&cases);
    assert_none(cases.len(), &failures);
}

#[test]
fn names_is_a_whole_word() {
    assert!(names("error: --ds: 1e300 is larger than --ds-max", "--ds"));
    assert!(names("error: invalid value 'x' for '--ds <DS>': …", "--ds"));
    assert!(!names(
        "error: --ds-max: 0.02 (allowed ds ≤ ds_max)",
        "--ds"
    ));
    assert!(!names("error: --r-range: [-1, 10]", "--r"));
    assert!(names(
        "error: --p, --l: the initial condition is all zero",
        "--p"
    ));
}

/// Runs `args` in a folder holding the specs.
fn run_in(dir: &TempDir, args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

/// Asserts a refusal in a fresh folder: exit 2, one line naming every one of `want`
/// (whole words for flags), nothing written; returns the line.
#[track_caller]
fn refused(args: &[&str], want: &[&str]) -> String {
    let dir = folder("messages-one");
    let before = tree(dir.path());
    let o = run_in(&dir, args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err:?}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err:?}");
    for w in want {
        let ok = if w.starts_with("--") {
            names(&err, w)
        } else {
            err.contains(w)
        };
        assert!(ok, "{args:?}: {err:?} does not name {w:?}");
    }
    assert_eq!(tree(dir.path()), before, "{args:?}: wrote files");
    err
}

#[test]
fn regress_flags_act_or_are_refused() {
    // issue 27, item 11: each of these was accepted with exit 0 and did nothing
    let poincare = [
        "poincare",
        "--p",
        "1,0,0",
        "--l",
        "0,0.1,1",
        "--t-end",
        "1",
        "--plane",
        "l_a=0",
        "--out",
        "c.parquet",
    ];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["pure", "--axis", "a", "--ratio", "1", "--out", "x.parquet"],
            "--out",
        ),
        (
            vec!["pure", "--axis", "a", "--ratio", "1", "--plot", "x.svg"],
            "--plot",
        ),
        (
            vec![
                "pure",
                "--axis",
                "a",
                "--range",
                "0,1,3",
                "--out",
                "p.parquet",
                "--json",
            ],
            "--json",
        ),
        (
            vec![
                "orbit",
                "continue",
                "--from-mode",
                "T_c",
                "--at-boundary",
                "2.27",
                "--r",
                "1",
            ],
            "--r",
        ),
        (
            vec![
                "orbit",
                "continue",
                "--from-mode",
                "T_c",
                "--at-boundary",
                "2.27",
                "--towards",
                "down",
            ],
            "--towards",
        ),
        (
            vec![
                "orbit",
                "continue",
                "--p",
                "1,0,0",
                "--l",
                "0,0.1,1",
                "--section",
                "l_a=0",
                "--r",
                "1",
            ],
            "--r",
        ),
        (
            vec![
                "orbit",
                "continue",
                "--from-mode",
                "T_c",
                "--section",
                "p_a=0",
            ],
            "--section",
        ),
        (
            vec![
                "orbit",
                "continue",
                "--from-mode",
                "T_c",
                "--direction",
                "falling",
            ],
            "--direction",
        ),
        (
            vec!["trajectory", "--list-figures", "--out", "t.parquet"],
            "--out",
        ),
        (
            vec!["trajectory", "--list-figures", "--figure", "tcflipreg"],
            "--figure",
        ),
        ([&poincare[..], &["--axes", "l_b,l_c"]].concat(), "--axes"),
        (
            vec![
                "ensemble",
                "ensemble.toml",
                "--out",
                "e",
                "--shards",
                "2",
                "--shard",
                "0",
                "--plot-format",
                "svg",
            ],
            "--plot-format",
        ),
        (
            vec![
                "atlas",
                "atlas.toml",
                "--out",
                "a",
                "--shards",
                "2",
                "--shard",
                "0",
                "--no-plot",
            ],
            "--no-plot",
        ),
    ];
    for (args, flag) in cases {
        refused(&args, &[flag]);
    }
    // an atlas's spec: the commands of one body would ignore its [atlas] table
    for cmd in ["sweep", "zones", "orbits"] {
        refused(
            &[cmd, "atlas.toml", "--out", "o"],
            &["atlas.toml:4:1: key `atlas`"],
        );
    }
}

#[test]
fn regress_messages_name_the_argument_at_fault() {
    // issue 27, item 12, the probe's cases one by one
    let cont = ["orbit", "continue", "--from-mode", "T_c"];
    let e = refused(
        &[&cont[..], &["--ds", "1e300"]].concat(),
        &["--ds", "--ds-max"],
    );
    assert!(e.starts_with("error: --ds:"), "{e}");
    let e = refused(&[&cont[..], &["--ds-max", "0.01"]].concat(), &["--ds-max"]);
    assert!(e.starts_with("error: --ds-max:"), "{e}");
    let e = refused(&[&cont[..], &["--r-min", "-1"]].concat(), &["--r-min"]);
    assert!(!e.contains("r-range") && !e.contains("r_range"), "{e}");
    refused(&[&cont[..], &["--r-max", "0"]].concat(), &["--r-max"]);
    refused(
        &[
            "slurm",
            "sweep.toml",
            "--shards",
            "2",
            "--out",
            "/proc/self",
        ],
        &["--out"],
    );
    let e = refused(&["sweep", "sweep.toml", "--threads", "-1"], &["--threads"]);
    assert!(e.contains("non-negative integer"), "{e}");
    // one limit for the shards of a job array, stated once, whatever the value
    for n in ["0", "1002", "2000000"] {
        let e = refused(
            &["slurm", "sweep.toml", "--shards", n],
            &["--shards", "1 ..= 1001"],
        );
        assert!(!e.contains("1000000"), "{e}");
    }
    // the tensors of an extreme ellipsoid: if they cannot be formed, the line names the
    // semiaxes (exit 0 is right once they can)
    let dir = folder("messages-body");
    let o = run_in(&dir, &["body", "--a", "1e-30"]);
    if o.status.code() != Some(0) {
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(names(&err, "--a"), "{err}");
    }
    refused(&["pure", "--axis", "a", "--ratio", "1e200"], &["--ratio"]);
}

#[test]
fn regress_a_numerical_failure_of_orbit_find_is_not_bad_input() {
    // Newton stopped after one iteration: a failure of the computation (exit 1, one line
    // saying where it started), not a usage error naming the guess
    let dir = folder("messages-orbit");
    let o = run_in(
        &dir,
        &[
            "orbit",
            "find",
            "--p",
            "1,0,0",
            "--l",
            "0,0.5,1",
            "--section",
            "l_a=0",
            "--max-iterations",
            "1",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("no periodic orbit found") && err.contains("Newton"),
        "{err}"
    );
}

#[test]
fn regress_spec_errors_are_located_without_serde_internals() {
    let dir = folder("messages-spec");
    let write = |name: &str, text: &[u8]| std::fs::write(dir.path().join(name), text).unwrap();
    write("u.toml", b"[ratio]\nvalues = [1.0]\nname = \"a\xffb\"\n");
    write("m.toml", b"modes = 1\n[ratio]\nvalues = [1.0]\n");
    write(
        "m2.toml",
        b"modes = [\"T_a\", 3]\n[ratio]\nvalues = [1.0]\n",
    );
    write(
        "f.toml",
        b"name = \"f\"\n[ratio]\nexistence = 20\n[atlas.families]\nb = 1\n",
    );
    write(
        "c.toml",
        b"name = \"c\"\n[ratio]\nexistence = 20\n[atlas]\nb_over_a = { values = [0.8] }\n\
          c_over_b = { values = [1e-31] }\n",
    );
    let err = |args: &[&str]| {
        let before = tree(dir.path());
        let o = run_in(&dir, args);
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
        assert_eq!(tree(dir.path()), before, "{args:?}: wrote files");
        e
    };
    // the first byte that is not UTF-8, by line and column
    let e = err(&["sweep", "u.toml", "--out", "o"]);
    assert!(
        e.starts_with("error: u.toml:3:10: key `name`: byte 0xff is not UTF-8"),
        "{e}"
    );
    for (f, want) in [
        (
            "m.toml",
            "expected \"all\" or a list of mode names such as [\"T_a\", \"F_bc\"]",
        ),
        ("m2.toml", "expected a mode name such as \"T_a\""),
    ] {
        let e = err(&["sweep", f, "--out", "o"]);
        assert!(e.contains("key `modes`") && e.contains(want), "{e}");
        assert!(!e.contains("untagged") && !e.contains("Modes"), "{e}");
    }
    let e = err(&["atlas", "f.toml", "--out", "o"]);
    assert!(
        e.contains("f.toml:5:5: key `b`") && e.contains("[atlas.families.NAME]"),
        "{e}"
    );
    assert!(!e.contains("struct") && !e.contains("FamilySpec"), "{e}");
    // a value derived from a grid key: the key it came from, located, with the values
    let e = err(&["atlas", "c.toml", "--out", "o"]);
    assert!(
        e.starts_with("error: c.toml:6:1: key `atlas.c_over_b`: c = b·c_over_b"),
        "{e}"
    );
}

#[test]
fn regress_tensor_bodies_have_no_r_over_ms() {
    // a body given by its tensors has no solid mass M_s: the zone table says n/a, not NaN
    let dir = folder("messages-tensor");
    std::fs::write(
        dir.path().join("t.toml"),
        "[body]\nm = [1, 2, 3]\ni = [1, 2, 3.5]\n[ratio]\nexistence = 10\n",
    )
    .unwrap();
    let o = run_in(&dir, &["zones", "t.toml", "--out", "z", "--no-plot"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("n/a") && !out.contains("NaN"), "{out}");
}
