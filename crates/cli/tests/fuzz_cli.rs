//! Fuzzing of the command line (issue 11): the real binary on the committed corpus of
//! bad argument vectors (`tests/fuzz/bad-args.jsonl`, every subcommand) and on seeded
//! random mutations of them, each in a fresh folder holding three small specs.
//! Asserted for every run: no panic, no hang (killed after a timeout), exit 0 or exit 2,
//! and on exit 2 exactly one line `error: …` on stderr and nothing created. The
//! generator is a seeded SplitMix64 (the runs are the same every time); `FUZZ_RUNS` and
//! `FUZZ_SEED` change the budget and the seed for a longer hunt.

use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

mod common;
use common::{BIN, TempDir};

const CORPUS: &str = include_str!("fuzz/bad-args.jsonl");

/// The specs every run finds in its folder.
const SPECS: &[(&str, &str)] = &[
    ("sweep.toml", include_str!("fuzz/sweep.toml")),
    ("zones.toml", include_str!("fuzz/zones.toml")),
    ("ensemble.toml", include_str!("fuzz/ensemble.toml")),
];

const SUBCOMMANDS: &[&str] = &[
    "body",
    "integrate",
    "floquet",
    "pure",
    "sweep",
    "zones",
    "trajectory",
    "ic",
    "ensemble",
    "poincare",
    "lyapunov",
];

const FLAGS: &[&str] = &[
    "--a",
    "--b",
    "--c",
    "--rho-s",
    "--rho-f",
    "--json",
    "--p",
    "--l",
    "--t-end",
    "--rtol",
    "--samples",
    "--out",
    "--plot",
    "--mode",
    "--ratio",
    "--energy",
    "--axis",
    "--range",
    "--threads",
    "--no-plot",
    "--figure",
    "--body-frame",
    "--pp",
    "--lp",
    "--p-dir",
    "--l-dir",
    "--plot-format",
    "--plane",
    "--direction",
    "--axes",
    "--interval",
    "--list-figures",
    "--",
    "-",
];

/// Values put in place of an argument: extreme numbers, odd text, other files.
const VALUES: &[&str] = &[
    "",
    "0",
    "-0",
    "1e-320",
    "-1e-300",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "-1",
    "2",
    "0.5",
    "18446744073709551616",
    "99999999999",
    "1,0,0",
    "0,0,0",
    "1e308,1e308,1e308",
    "?,0,0",
    "+?,-?,0",
    "0,1,3",
    "a\nb",
    "x\ty",
    "\r",
    "\u{1b}[31m",
    "ζ€🦀",
    "T_c",
    "F_ac",
    "a",
    "all",
    "l_a=0",
    "p_b=1e308",
    "l_b,l_c",
    "both",
    "png",
    "none",
    "tcflipreg",
    "zone7fol:dark-grey",
    "i.parquet",
    "t.svg",
    "sub/i.parquet",
    "z",
    "sweep.toml",
    "zones.toml",
    "ensemble.toml",
    ".",
    "..",
];

/// Values that would ask for a long computation where a time is expected.
const LONG: &[&str] = &["1e308", "-1e308", "18446744073709551616", "99999999999"];

/// SplitMix64: small, seeded, the same sequence everywhere.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn pick<'a>(&mut self, v: &[&'a str]) -> &'a str {
        v[self.below(v.len())]
    }
}

fn corpus() -> Vec<Vec<String>> {
    CORPUS
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

/// A value for the argument after `flag`: not a long time span for a time argument.
fn value_for(rng: &mut Rng, flag: Option<&OsString>) -> OsString {
    let timed = flag.is_some_and(|f| f == "--t-end" || f == "--interval");
    loop {
        let v = if rng.below(12) == 0 {
            "7".repeat(1 + rng.below(5000))
        } else {
            rng.pick(VALUES).to_string()
        };
        if !(timed && LONG.contains(&v.as_str())) {
            return v.into();
        }
    }
}

/// One random edit of an argument vector.
fn mutate(rng: &mut Rng, args: &mut Vec<OsString>) {
    let at = rng.below(args.len() + 1);
    match rng.below(8) {
        0 | 1 if at < args.len() => {
            let flag = at.checked_sub(1).map(|k| args[k].clone());
            if !(flag
                .as_ref()
                .is_some_and(|f| f == "--t-end" || f == "--interval"))
            {
                args[at] = value_for(rng, flag.as_ref());
            }
        }
        2 if at < args.len() => {
            args.remove(at);
        }
        3 if at < args.len() => {
            let a = args[at].clone();
            args.insert(at, a);
        }
        4 => {
            let flag: OsString = rng.pick(FLAGS).into();
            let v = value_for(rng, Some(&flag));
            args.insert(at, v);
            args.insert(at, flag);
        }
        5 if !args.is_empty() => args[0] = rng.pick(SUBCOMMANDS).into(),
        6 if at < args.len() => {
            let mut s = args[at].to_string_lossy().into_owned();
            let c = ['\n', '\u{0}', '\t', '\u{7}', '\u{1b}', '\u{85}'][rng.below(6)];
            let cut = s.char_indices().map(|(k, _)| k).nth(rng.below(s.len() + 1));
            if c != '\u{0}' {
                s.insert(cut.unwrap_or(s.len()), c);
                args[at] = s.into();
            }
        }
        7 if at < args.len() => {
            // not UTF-8
            let mut b = args[at].clone().into_vec();
            b.extend_from_slice(&[0xff, 0xfe]);
            args[at] = OsString::from_vec(b);
        }
        _ => {}
    }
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

/// Runs one vector; an error describes what broke the contract.
fn check(args: &[OsString]) -> Result<i32, String> {
    let dir = TempDir::new("fuzz");
    for (name, text) in SPECS {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let before = tree(dir.path());
    let err_path = dir.path().join(".stderr");
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Err("hung (killed after 30 s)".into());
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stderr = String::from_utf8_lossy(&std::fs::read(&err_path).unwrap()).into_owned();
    std::fs::remove_file(&err_path).unwrap();
    let code = status
        .code()
        .ok_or_else(|| format!("killed by a signal: {status:?}; stderr {stderr:?}"))?;
    if code == 101 || stderr.contains("panicked") {
        return Err(format!("panicked: {stderr:?}"));
    }
    match code {
        0 => Ok(0),
        2 => {
            if stderr.lines().count() != 1 || !stderr.starts_with("error: ") {
                return Err(format!("exit 2 without one line `error: …`: {stderr:?}"));
            }
            let after = tree(dir.path());
            if after != before {
                return Err(format!(
                    "exit 2 but the folder changed: {before:?} -> {after:?}; {stderr:?}"
                ));
            }
            Ok(2)
        }
        c => Err(format!("exit {c}: {stderr:?}")),
    }
}

fn env_or(key: &str, default: u64) -> u64 {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn fuzz_cli_arguments() {
    let started = Instant::now();
    let seeds = corpus();
    let runs = env_or("FUZZ_RUNS", 600) as usize;
    let mut rng = Rng(env_or("FUZZ_SEED", 0x6b69_7263_6868_6f66));
    // the corpus as it is, then mutations of it
    let mut vectors: Vec<Vec<OsString>> = seeds
        .iter()
        .map(|v| v.iter().map(OsString::from).collect())
        .collect();
    while vectors.len() < runs.max(seeds.len()) {
        let mut v: Vec<OsString> = seeds[rng.below(seeds.len())]
            .iter()
            .map(OsString::from)
            .collect();
        for _ in 0..1 + rng.below(2) {
            mutate(&mut rng, &mut v);
        }
        vectors.push(v);
    }
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(vec![]);
    let codes = Mutex::new([0usize; 3]);
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(v) = vectors.get(k) else { break };
                    match check(v) {
                        Ok(c) => codes.lock().unwrap()[c as usize] += 1,
                        Err(e) => failures.lock().unwrap().push(format!("{v:?}: {e}")),
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} runs broke the contract:\n{}",
        failures.len(),
        vectors.len(),
        failures.join("\n")
    );
    let [ok, _, refused] = codes.into_inner().unwrap();
    // every vector of the corpus is bad input, and the mutations still mostly are
    assert!(refused > vectors.len() / 2, "{refused} refused, {ok} ran");
    eprintln!(
        "{} command lines: {refused} refused, {ok} ran, in {:.1} s",
        vectors.len(),
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn corpus_is_refused() {
    // each vector of the corpus is refused (exit 2), so the mutations start from bad input
    for v in corpus() {
        let args: Vec<OsString> = v.iter().map(OsString::from).collect();
        assert_eq!(check(&args), Ok(2), "{v:?}");
    }
}
