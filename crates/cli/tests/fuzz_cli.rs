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

/// What the output-hazard fuzzer puts where kirchhoff keeps a file of its own.
const HAZARDS: &[&str] = &[
    "symlink",
    "dangling",
    "hardlink",
    "fifo",
    "folder",
    "read-only",
];

/// Every entry below `dir`: path → bytes (files), link target (links), or its kind.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = vec![];
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(dir).unwrap().display().to_string();
            let t = std::fs::symlink_metadata(&p).unwrap().file_type();
            let v = if t.is_symlink() {
                std::fs::read_link(&p).unwrap().into_os_string().into_vec()
            } else if t.is_dir() {
                stack.push(p);
                b"<folder>".to_vec()
            } else if t.is_file() {
                std::fs::read(&p).unwrap()
            } else {
                b"<special>".to_vec()
            };
            out.push((rel, v));
        }
    }
    out.sort();
    out
}

/// Runs `args` in `dir` (bounded: a fifo must never block a run), and checks the
/// contract of a refused unsafe output folder: exit 2, one line `error: …` naming
/// `named`, and nothing changed anywhere in `dir` (the victims outside the output
/// folder included).
fn check_refused(dir: &Path, args: &[&str], named: &[&str]) -> Result<(), String> {
    let before = contents(dir);
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Err("hung (killed after 30 s)".into());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    if o.status.code() != Some(2) {
        return Err(format!("exit {:?}: {stderr:?}", o.status.code()));
    }
    if stderr.lines().count() != 1 || !stderr.starts_with("error: ") {
        return Err(format!("exit 2 without one line `error: …`: {stderr:?}"));
    }
    if let Some(n) = named.iter().find(|n| !stderr.contains(*n)) {
        return Err(format!("the refusal does not name {n}: {stderr:?}"));
    }
    let after = contents(dir);
    if after != before {
        let changed: Vec<&String> = after
            .iter()
            .filter(|e| !before.contains(e))
            .chain(before.iter().filter(|e| !after.contains(e)))
            .map(|e| &e.0)
            .collect();
        return Err(format!("the folder changed: {changed:?}; {stderr:?}"));
    }
    Ok(())
}

/// One seeded case of the output-hazard fuzzer: a command (sweep, zones, ensemble), an
/// output folder spelled one of several ways, with or without a previous run, and a
/// hazard at the lock or the manifest, or the spec itself where an output goes.
fn hazard_case(rng: &mut Rng) -> Result<String, String> {
    let dir = TempDir::new("fuzz-hazard");
    let d = dir.path();
    for (name, text) in SPECS {
        std::fs::write(d.join(name), text).unwrap();
    }
    std::fs::create_dir(d.join("sub")).unwrap();
    let (cmd, spec, output) = [
        ("sweep", "sweep.toml", "stability.parquet"),
        ("zones", "zones.toml", "zones.parquet"),
        ("ensemble", "ensemble.toml", "ens.parquet"),
    ][rng.below(3)];
    let spelled = rng.pick(&["out", "./out", "out/", "sub/../out"]);
    let mut args: Vec<String> = [cmd, spec, "--out", spelled]
        .iter()
        .map(|s| s.to_string())
        .collect();
    if cmd == "zones" {
        args.push("--no-plot".into());
    }
    let previous = rng.below(2) == 0;
    if previous {
        let o = Command::new(BIN)
            .args(&args)
            .current_dir(d)
            .output()
            .unwrap();
        if !o.status.success() {
            return Err(format!("{args:?}: {}", String::from_utf8_lossy(&o.stderr)));
        }
    } else {
        std::fs::create_dir(d.join("out")).unwrap();
    }
    let out = d.join("out");
    let victim = d.join("victim");
    std::fs::write(&victim, b"precious").unwrap();
    let case = rng.below(3);
    let desc;
    let named: Vec<String>;
    if case == 2 {
        // the spec where an output goes: the same file by a hard link, or the spec read
        // from the output folder under the output's name
        let spec_text = std::fs::read(d.join(spec)).unwrap();
        let _ = std::fs::remove_file(out.join(output));
        if rng.below(2) == 0 {
            std::fs::hard_link(d.join(spec), out.join(output)).unwrap();
            desc = format!("{args:?} with {output} a hard link of the spec");
        } else {
            std::fs::write(out.join(output), &spec_text).unwrap();
            let spec_path = format!("{spelled}/{output}").replace("//", "/");
            desc = format!("{cmd} {spec_path} (the spec named like its output)");
            args[1] = spec_path;
        }
        named = vec!["--out".into(), output.into(), "spec".into()];
    } else {
        let file = [".kirchhoff.lock", "kirchhoff-manifest.json"][case];
        let hazard = rng.pick(HAZARDS);
        let hazard = if hazard == "read-only" && file == ".kirchhoff.lock" {
            "fifo"
        } else {
            hazard
        };
        let at = out.join(file);
        let _ = std::fs::remove_file(&at);
        let word = match hazard {
            "symlink" => {
                std::os::unix::fs::symlink(&victim, &at).unwrap();
                "symbolic link"
            }
            "dangling" => {
                std::os::unix::fs::symlink(d.join("absent"), &at).unwrap();
                "symbolic link"
            }
            "hardlink" => {
                std::fs::hard_link(&victim, &at).unwrap();
                "hard links"
            }
            "fifo" => {
                let s = Command::new("mkfifo").arg(&at).status().unwrap();
                assert!(s.success());
                "fifo"
            }
            "folder" => {
                std::fs::create_dir(&at).unwrap();
                "folder"
            }
            _ => {
                std::fs::write(&at, b"{}").unwrap();
                let mut p = std::fs::metadata(&at).unwrap().permissions();
                std::os::unix::fs::PermissionsExt::set_mode(&mut p, 0o444);
                std::fs::set_permissions(&at, p).unwrap();
                "read-only"
            }
        };
        desc = format!("{args:?} with a {hazard} at {file} (previous run: {previous})");
        named = vec!["--out".into(), file.into(), word.into()];
    }
    let named: Vec<&str> = named.iter().map(String::as_str).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    check_refused(d, &args, &named).map_err(|e| format!("{desc}: {e}"))?;
    if d.join("absent").exists() {
        return Err(format!(
            "{desc}: a file was created at a dangling link's target"
        ));
    }
    Ok(desc)
}

#[test]
fn fuzz_output_hazards_at_the_lock_the_manifest_and_the_spec() {
    let runs = env_or("FUZZ_HAZARD_RUNS", 48) as usize;
    let mut rng = Rng(env_or("FUZZ_SEED", 0x6b69_7263_6868_6f66) ^ 0x0000_7574_7361_6665);
    let cases: Vec<u64> = (0..runs).map(|_| rng.next()).collect();
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(vec![]);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&seed) = cases.get(k) else { break };
                    if let Err(e) = hazard_case(&mut Rng(seed)) {
                        failures.lock().unwrap().push(e);
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {runs} hazards broke the contract:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
