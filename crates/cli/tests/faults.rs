//! Fault tests of the output sets (issue 11): signals at random moments of a sweep, a
//! zones run and an ensemble (SIGTERM, SIGINT, kill -9), concurrent runs into one folder,
//! a full disk (a file-size limit always; a small tmpfs when root), read-only folders,
//! and paths at `--out` that must not be replaced (fifos, links, devices, read-only
//! files, the same file twice). The contract: the previous results stay byte for byte,
//! a refused or interrupted run leaves no debris, a killed run's debris is cleared by
//! the next start, and every refusal is one line.

mod common;

use common::{BIN, TempDir, run};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file below `dir` (relative path → bytes), hidden ones included.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut m = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            if meta.is_dir() {
                stack.push(p);
            } else if meta.is_file() {
                m.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    m
}

/// Names in `dir` that a run leaves only while it runs or when it dies.
fn debris(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".kirchhoff") || n.contains(".tmp-"))
        .collect()
}

fn one_line_error(o: &Output) -> String {
    let e = stderr(o);
    let lines: Vec<&str> = e.lines().collect();
    assert_eq!(lines.len(), 1, "one line expected: {e:?}");
    assert!(lines[0].starts_with("error: "), "{e:?}");
    lines[0].to_string()
}

/// A sweep spec over every mode with `n` ratios each (6n points) into `out`.
fn sweep_spec(dir: &Path, name: &str, n: usize, out: &str) -> String {
    let text = format!(
        "name = \"{name}\"\nmodes = \"all\"\n[ratio]\nexistence = {n}\n[tolerances]\nrtol = 1e-10\n\
         [output]\ndir = \"{out}\"\n"
    );
    std::fs::write(dir.join(format!("{name}.toml")), text).unwrap();
    format!("{name}.toml")
}

/// An ensemble spec: the caption members of zone 7 with Lyapunov exponents over
/// `lyap_t` time units.
fn ensemble_spec(dir: &Path, lyap_t: f64) -> String {
    let text = format!(
        "name = \"ens\"\nt_end = 20.0\nrtol = 1e-10\nsamples = 201\nlyapunov = true\n\
         lyapunov_t_end = {lyap_t}\nlyapunov_interval = 1.0\n\
         [targets]\np_dot_p = 446.3902\nenergy = 85.6795\nl_dot_p = 0.0\n\
         [[member]]\nlabel = \"dark grey\"\np = \"0,-?,0\"\nl = \"+?,0,0.02\"\n\
         [[member]]\nlabel = \"black\"\np_dir = \"-11.4025,-11.4025,-13.6511\"\nl_dir = \"-1,1,0\"\n\
         [[member]]\nlabel = \"family\"\np = \"-?,0,0\"\nl = \"0,+?,0\"\nvary = \"l_c\"\n\
         grid = {{ linspace = [0.1, 1.1, 24] }}\n"
    );
    std::fs::write(dir.join("ens.toml"), text).unwrap();
    "ens.toml".into()
}

fn spawn(dir: &Path, args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the kirchhoff binary starts")
}

/// Waits until the run has its staging folder in `out` (it is computing), or panics.
fn wait_running(child: &mut Child, out: &Path) {
    let start = Instant::now();
    loop {
        if out.exists()
            && debris(out)
                .iter()
                .any(|n| n.starts_with(".kirchhoff-stage-"))
        {
            return;
        }
        if let Some(s) = child.try_wait().unwrap() {
            panic!("the run ended before it could be interrupted: {s:?}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(ok.success());
}

/// Waits for the child (at most 120 s) and returns its output.
fn finish(mut child: Child) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("the run did not stop within 120 s of the signal");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

/// Deterministic "random" moments: delays in [0, 400) ms from a fixed LCG.
fn delays(seed: u64, n: usize) -> Vec<u64> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 33) % 400
        })
        .collect()
}

/// Runs `long` (which writes into `out`) three times, stopping it with SIGTERM, SIGINT
/// and kill -9 at a random moment after it started computing, and checks the contract
/// against the complete previous results in `out`; then `short` (the same command on a
/// small problem) clears a killed run's debris.
fn interrupt_all_ways(dir: &Path, out: &str, long: &[&str], short: &[&str], seed: u64) {
    let out_dir = dir.join(out);
    let o = run(dir, short);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = snapshot(&out_dir);
    assert!(
        before
            .keys()
            .any(|k| k.ends_with("kirchhoff-manifest.json"))
    );
    for (sig, delay) in ["TERM", "INT", "USR1", "KILL"]
        .into_iter()
        .zip(delays(seed, 4))
    {
        let mut child = spawn(dir, long);
        wait_running(&mut child, &out_dir);
        std::thread::sleep(Duration::from_millis(delay));
        signal(&child, sig);
        let o = finish(child);
        match sig {
            "TERM" | "INT" | "USR1" => {
                let code = match sig {
                    "TERM" => 143,
                    "INT" => 130,
                    _ => 138,
                };
                assert_eq!(o.status.code(), Some(code), "{sig}: {}", stderr(&o));
                let line = one_line_error(&o);
                assert!(line.contains(&format!("SIG{sig}")), "{line}");
                assert_eq!(debris(&out_dir), Vec::<String>::new(), "{sig} left debris");
            }
            _ => {
                use std::os::unix::process::ExitStatusExt;
                assert_eq!(o.status.signal(), Some(9));
            }
        }
        // the previous results, byte for byte (a killed run's debris aside)
        let after: BTreeMap<_, _> = snapshot(&out_dir)
            .into_iter()
            .filter(|(k, _)| !k.to_string_lossy().starts_with(".kirchhoff"))
            .collect();
        assert_eq!(
            after.keys().collect::<Vec<_>>(),
            before.keys().collect::<Vec<_>>(),
            "{sig}"
        );
        assert!(after == before, "{sig}: the previous results changed");
    }
    // after kill -9: the lock and the staging folder are left; the next start clears
    // them and says so
    assert!(
        !debris(&out_dir).is_empty(),
        "kill -9 leaves its staging folder"
    );
    let o = run(dir, short);
    assert!(o.status.success(), "{}", stderr(&o));
    let notes = stderr(&o);
    assert!(
        notes.contains("note: a lock left in") && notes.contains("was cleared"),
        "{notes}"
    );
    assert!(notes.contains("note: removed"), "{notes}");
    assert_eq!(debris(&out_dir), Vec::<String>::new());
}

#[test]
fn fault_signals_during_a_sweep_keep_the_previous_table() {
    let dir = TempDir::new("sig-sweep");
    let long = sweep_spec(dir.path(), "long", 400_000, "out");
    let short = sweep_spec(dir.path(), "short", 50, "out");
    interrupt_all_ways(
        dir.path(),
        "out",
        &["sweep", &long, "--threads", "2"],
        &["sweep", &short],
        1,
    );
}

/// A repeated signal during the clean stop (Slurm's step daemon may deliver one
/// `scancel --signal` twice; a time limit sends USR1, then TERM) is ignored: the run
/// still stops cleanly with its one-line message, exits with the code of the signal it
/// names and leaves nothing staged. (A second signal used to end the process at once,
/// silently.) Which of USR1 and TERM is "first" is up to the kernel and the threads that
/// run the handlers when they arrive 2 ms apart on a loaded machine, so either is accepted.
#[test]
fn fault_repeated_signals_still_stop_cleanly() {
    let dir = TempDir::new("sig-repeat");
    let long = sweep_spec(dir.path(), "long", 400_000, "out");
    let out = dir.path().join("out");
    for delay in delays(7, 3) {
        let mut child = spawn(dir.path(), &["sweep", &long, "--threads", "2"]);
        wait_running(&mut child, &out);
        std::thread::sleep(Duration::from_millis(delay));
        for sig in ["USR1", "USR1", "TERM"] {
            signal(&child, sig);
            std::thread::sleep(Duration::from_millis(2));
        }
        let o = finish(child);
        let line = one_line_error(&o);
        let named = match o.status.code() {
            Some(138) => "stopped by SIGUSR1",
            Some(143) => "stopped by SIGTERM",
            c => panic!("delay {delay}: exit {c:?}: {line}"),
        };
        assert!(line.contains(named), "delay {delay}: {line}");
        // (a folder the run created is removed with what it staged)
        assert!(
            !out.exists() || debris(&out).is_empty(),
            "{:?}",
            debris(&out)
        );
    }
}

#[test]
fn fault_signals_during_zones_keep_the_previous_set() {
    let dir = TempDir::new("sig-zones");
    let long = sweep_spec(dir.path(), "long", 250_000, "out");
    let short = sweep_spec(dir.path(), "short", 300, "out");
    interrupt_all_ways(
        dir.path(),
        "out",
        &["zones", &long, "--threads", "2"],
        &["zones", &short],
        2,
    );
}

#[test]
fn fault_signals_during_an_ensemble_keep_the_previous_set() {
    let dir = TempDir::new("sig-ens");
    // the same members (so the same output names), short and long exponents
    ensemble_spec(dir.path(), 5.0);
    std::fs::rename(dir.path().join("ens.toml"), dir.path().join("short.toml")).unwrap();
    ensemble_spec(dir.path(), 3000.0);
    interrupt_all_ways(
        dir.path(),
        "out",
        &["ensemble", "ens.toml", "--out", "out", "--threads", "2"],
        &["ensemble", "short.toml", "--out", "out"],
        3,
    );
}

#[test]
fn fault_signals_during_a_trajectory_keep_the_previous_table_and_figure() {
    // one integration that cannot stop half-way: the signal watcher removes what is
    // staged and exits at once
    let dir = TempDir::new("sig-traj");
    std::fs::create_dir(dir.path().join("out")).unwrap();
    let args = |t_end: &str, samples: &str| -> Vec<String> {
        [
            "trajectory",
            "--figure",
            "tcflipreg",
            "--t-end",
            t_end,
            "--samples",
            samples,
            "--out",
            "out/t.parquet",
            "--plot",
            "out/t.png",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let long = args("50000", "2000000");
    let short = args("1", "11");
    let long: Vec<&str> = long.iter().map(String::as_str).collect();
    let short: Vec<&str> = short.iter().map(String::as_str).collect();
    interrupt_all_ways(dir.path(), "out", &long, &short, 4);
}

#[test]
fn fault_a_second_run_into_the_same_folder_is_refused_naming_the_first() {
    let dir = TempDir::new("lock");
    let long = sweep_spec(dir.path(), "long", 400_000, "out");
    let short = sweep_spec(dir.path(), "short", 50, "out");
    let mut first = spawn(dir.path(), &["sweep", &long, "--threads", "1"]);
    wait_running(&mut first, &dir.path().join("out"));
    let o = run(dir.path(), &["sweep", &short]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let line = one_line_error(&o);
    assert!(
        line.contains(&format!("pid {}", first.id()))
            && line.contains("on host")
            && line.contains("started")
            && line.contains("kirchhoff sweep"),
        "{line}"
    );
    // a zones run into the same folder as well
    let o = run(dir.path(), &["zones", &short, "--no-plot"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    signal(&first, "TERM");
    let o = finish(first);
    assert_eq!(o.status.code(), Some(143));
    // free again
    let o = run(dir.path(), &["sweep", &short]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `sh -c 'trap "" XFSZ; ulimit -f KB; exec kirchhoff ARGS'`: writes beyond the limit
/// fail with EFBIG instead of killing the process.
fn run_with_file_limit(dir: &Path, kb: u64, args: &[&str]) -> Output {
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f {kb}; exec '{BIN}' {}",
            quoted.join(" ")
        ))
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn fault_a_full_disk_keeps_the_previous_set_and_says_which_file() {
    // (a file-size limit: works without root; the tmpfs variant is below)
    let dir = TempDir::new("fsize");
    let o = run(dir.path(), &["zones", "--out", "r", "--no-plot"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = snapshot(&dir.path().join("r"));
    // ~520 kB for the sweep table: 100 kB blocks (ulimit -f counts 1 kB blocks)
    let o = run_with_file_limit(dir.path(), 100, &["zones", "--out", "r"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let line = one_line_error(&o);
    assert!(
        line.starts_with("error: cannot write 'r/") && line.contains("File too large"),
        "{line}"
    );
    assert_eq!(line.matches("File too large").count(), 1, "{line}");
    assert!(snapshot(&dir.path().join("r")) == before);
    assert_eq!(debris(&dir.path().join("r")), Vec::<String>::new());
    // into a new folder: nothing is left, not even the folder
    let o = run_with_file_limit(dir.path(), 100, &["zones", "--out", "new/r"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!dir.path().join("new").exists());
}

/// Mounts a tmpfs of `kb` kB (read-only if asked) at `at`; false if not permitted.
fn mount_tmpfs(at: &Path, kb: u64, ro: bool) -> bool {
    std::fs::create_dir_all(at).unwrap();
    let opts = format!("size={kb}k{}", if ro { ",ro" } else { "" });
    Command::new("mount")
        .args(["-t", "tmpfs", "-o", &opts, "tmpfs"])
        .arg(at)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

struct Mount(PathBuf);
impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn fault_a_full_tmpfs_keeps_the_previous_set() {
    let dir = TempDir::new("tmpfs");
    let at = dir.path().join("disk");
    if !mount_tmpfs(&at, 1200, false) {
        eprintln!("skipped: mounting a tmpfs needs root (the file-size test covers ENOSPC's path)");
        return;
    }
    let _m = Mount(at.clone());
    let o = run(&at, &["zones", "--out", "r", "--no-plot"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = snapshot(&at.join("r"));
    // the figures (~180 kB) and a second set of tables do not fit beside the first set
    let o = run(&at, &["zones", "--out", "r"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let line = one_line_error(&o);
    assert!(
        line.starts_with("error: cannot write 'r/")
            && line.ends_with("No space left on device")
            && line.matches("No space left").count() == 1,
        "{line}"
    );
    assert!(snapshot(&at.join("r")) == before);
    assert_eq!(debris(&at.join("r")), Vec::<String>::new());
}

#[test]
fn fault_a_read_only_folder_is_refused_before_any_work() {
    let dir = TempDir::new("rofs");
    let at = dir.path().join("ro");
    if !mount_tmpfs(&at, 100, true) {
        eprintln!("skipped: mounting a read-only tmpfs needs root");
        return;
    }
    let _m = Mount(at.clone());
    for args in [
        vec!["zones", "--out", "ro/r", "--no-plot"],
        vec!["zones", "--out", "ro", "--no-plot"],
        vec![
            "integrate",
            "--p",
            "1,0,0",
            "--l",
            "0,1,0",
            "--t-end",
            "1",
            "--out",
            "ro/t.parquet",
        ],
    ] {
        let o = run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let line = one_line_error(&o);
        assert!(
            line.contains("--out") && line.contains("Read-only file system"),
            "{line}"
        );
    }
}

#[test]
fn fault_paths_that_are_not_regular_writable_files_are_not_replaced() {
    let dir = TempDir::new("paths");
    let d = dir.path();
    assert!(
        Command::new("mkfifo")
            .arg(d.join("fifo"))
            .status()
            .unwrap()
            .success()
    );
    std::fs::write(d.join("target.parquet"), b"precious").unwrap();
    std::os::unix::fs::symlink("target.parquet", d.join("link.parquet")).unwrap();
    std::fs::write(d.join("ro.parquet"), b"protected").unwrap();
    let mut perm = std::fs::metadata(d.join("ro.parquet"))
        .unwrap()
        .permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perm, 0o444);
    std::fs::set_permissions(d.join("ro.parquet"), perm).unwrap();
    std::fs::write(d.join("tc.png"), b"old figure").unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    std::fs::hard_link(d.join("tc.png"), d.join("hard.png")).unwrap();
    let before = snapshot(d);
    let traj = |out: &str, plot: Option<&str>| {
        let mut a = vec![
            "trajectory",
            "--figure",
            "tcflipreg",
            "--t-end",
            "1",
            "--samples",
            "11",
            "--out",
        ];
        a.push(out);
        if let Some(p) = plot {
            a.push("--plot");
            a.push(p);
        }
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (traj("fifo", None), "is a fifo"),
        (traj("link.parquet", None), "is a symbolic link"),
        (traj("/dev/null", None), "is a character device"),
        (traj("ro.parquet", None), "is read-only"),
        (traj(".", None), "is not a file path"),
        (traj("sub", None), "is a folder"),
        (traj("tc.png", Some("./tc.png")), "is the same file as"),
        (
            traj("t.parquet", Some("link.parquet")),
            "must end in .svg, .png or .pdf",
        ),
        (traj("hard.png", Some("tc.png")), "is the same file as"),
        (traj("t.png", Some("sub/../t.png")), "is the same file as"),
        (
            traj("t.png", Some("nosuch/../t.png")),
            "folder 'nosuch/..' does not exist",
        ),
    ];
    for (args, expect) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run(d, &a);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", stderr(&o));
        let line = one_line_error(&o);
        assert!(line.contains(expect), "{a:?}: {line}");
        assert!(snapshot(d) == before, "{a:?} changed the folder");
        assert_eq!(debris(d), Vec::<String>::new(), "{a:?}");
    }
    let m = std::fs::symlink_metadata(d.join("fifo")).unwrap();
    assert!(std::os::unix::fs::FileTypeExt::is_fifo(&m.file_type()));
    assert!(
        std::fs::symlink_metadata(d.join("link.parquet"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
}

#[test]
fn fault_a_legal_long_output_name_is_written() {
    let dir = TempDir::new("long");
    let name = format!("{}.parquet", "x".repeat(247));
    assert_eq!(name.len(), 255);
    let o = run(
        dir.path(),
        &[
            "integrate",
            "--p",
            "1,0,0",
            "--l",
            "0,1,0",
            "--t-end",
            "1",
            "--samples",
            "11",
            "--out",
            &name,
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join(&name).is_file());
}

#[test]
fn fault_the_manifest_says_which_files_belong_together() {
    let dir = TempDir::new("manifest");
    let o = run(dir.path(), &["zones", "--out", "r"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.path().join("r/kirchhoff-manifest.json")).unwrap();
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    let files = m["files"].as_object().unwrap();
    let names: Vec<&str> = files.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "report.html",
            "stability.parquet",
            "zone-boundaries.parquet",
            "zones.parquet",
            "zones.png",
            "zones.svg"
        ]
    );
    let run_id = files["zones.parquet"]["run"].as_str().unwrap().to_string();
    for (n, f) in files {
        assert_eq!(f["run"], run_id.as_str(), "{n}");
        let len = std::fs::metadata(dir.path().join("r").join(n))
            .unwrap()
            .len();
        assert_eq!(f["bytes"].as_u64(), Some(len), "{n}");
    }
    assert_eq!(m["runs"][&run_id]["command"], "zones");
    // the tables carry the run id
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let r =
        SerializedFileReader::new(std::fs::File::open(dir.path().join("r/zones.parquet")).unwrap())
            .unwrap();
    let kv = r.metadata().file_metadata().key_value_metadata().unwrap();
    assert!(
        kv.iter()
            .any(|k| k.key == "run_id" && k.value.as_deref() == Some(run_id.as_str()))
    );
    // a second, different run into the folder: its files replace the old entries, and
    // the old run is forgotten once it owns nothing
    let o = run(dir.path(), &["zones", "--out", "r", "--no-plot"]);
    assert!(o.status.success());
    let m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("r/kirchhoff-manifest.json")).unwrap(),
    )
    .unwrap();
    let runs = m["runs"].as_object().unwrap();
    assert_eq!(runs.len(), 2, "the figures still belong to the first run");
    assert_eq!(m["files"]["zones.png"]["run"], run_id.as_str());
    assert_ne!(m["files"]["zones.parquet"]["run"], run_id.as_str());
    assert_eq!(
        runs[&run_id]["files"],
        serde_json::json!(["zones.svg", "zones.png"])
    );
}
