//! Signals against budget-bound points and at the very start of a run (issue 27, items 9
//! and 10): a SIGTERM stops a sweep inside its points' integrations, well within one
//! point's budget, and a signal that arrives before `main` is a clean exit with its code,
//! never death by the signal.

mod common;

use common::{BIN, TempDir, stderr};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The paper's ellipsoid flattened to `c = 1e-15`, by its tensors (`kirchhoff body --a 1
/// --b 0.8 --c 1e-15 --json` at commit d50d620): every `T_a` and `T_b` point spends the
/// whole work budget (10⁶ steps in 10⁶ one-step segments).
const FLAT_BODY: &str = "[body]\nm = [3.351032163829115e-15, 3.351032163829116e-15, 1.676856356036371]\n\
     i = [0.15286569833807198, 0.26681553895970095, 1.099138549735949e-15]\n";

fn debris(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".kirchhoff") || n.contains(".tmp-"))
        .collect()
}

/// Waits (at most 120 s) for the child to end.
fn wait(child: &mut Child) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("the run did not stop within 120 s of the signal");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn kill(child: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child's pid, which has not been reaped.
    #[allow(unsafe_code)]
    let rc = unsafe { libc::kill(child.id() as i32, sig) };
    assert_eq!(rc, 0);
}

#[test]
fn fault_sigterm_stops_a_sweep_of_budget_bound_points_within_one_points_budget() {
    // One budget-bound point, on its own (the floquet command: the scalar integrator), sets
    // the scale: a stop must come within that time. Stopped only between chunks, a sweep
    // of such points ran on for whole chunks of them (47–101 s with the probe's machine,
    // a chunk of eight points in eight lanes 4.5 s here); polled inside the
    // integrations, it stops within CANCEL_POLL_STEPS steps of every lane.
    let dir = TempDir::new("budget-sigterm");
    let t0 = Instant::now();
    let one = Command::new(BIN)
        .args(["floquet", "--mode", "T_a", "--ratio", "2e-15"])
        .args(["--a", "1", "--b", "0.8", "--c", "1e-15"])
        .output()
        .unwrap();
    let one_point = t0.elapsed();
    let msg = stderr(&one);
    assert_eq!(one.status.code(), Some(1), "{msg}");
    assert!(
        msg.contains("work budget spent") && msg.contains("1000000 steps"),
        "{msg}"
    );

    let spec = format!(
        "name = \"flat\"\nmodes = [\"T_a\", \"T_b\"]\n{FLAT_BODY}[ratio]\nexistence = 64\n"
    );
    std::fs::write(dir.path().join("flat.toml"), spec).unwrap();
    let out = dir.path().join("out");
    for (sig, code, name) in [
        (libc::SIGTERM, 143, "SIGTERM"),
        (libc::SIGINT, 130, "SIGINT"),
    ] {
        let mut child = Command::new(BIN)
            .args(["sweep", "flat.toml", "--out", "out", "--threads", "2"])
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // computing: its staging folder exists, and a while into the points
        let start = Instant::now();
        while !(out.exists()
            && debris(&out)
                .iter()
                .any(|n| n.starts_with(".kirchhoff-stage-")))
        {
            assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
            assert!(start.elapsed() < Duration::from_secs(60), "never started");
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(300));
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
        let signalled = Instant::now();
        kill(&child, sig);
        let status = wait(&mut child);
        let stop = signalled.elapsed();
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(status.code(), Some(code), "{name}: {err}");
        assert!(err.contains(&format!("stopped by {name}")), "{err}");
        assert!(
            stop < one_point,
            "{name}: stopped {stop:?} after the signal; one budget-bound point takes \
             {one_point:?}"
        );
        assert!(
            !out.exists() || debris(&out).is_empty(),
            "{:?}",
            debris(&out)
        );
        assert!(!out.join("stability.parquet").exists());
    }
}

/// `SigCgt` of `/proc/PID/status` (the signals with a handler), if the process is there.
fn caught(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("SigCgt:"))?;
    u64::from_str_radix(line[7..].trim(), 16).ok()
}

#[test]
fn fault_a_signal_before_main_is_a_clean_exit() {
    // The Rust runtime installs its SIGSEGV handler (stack overflows) before `main`; a
    // SIGINT or SIGTERM sent the moment that handler is seen, while the program's own
    // handlers are not yet installed, used to end the process by the signal. Now the
    // signals are blocked from the binary's constructor on and handled as `main` starts:
    // the exit is 130 / 143 with its one line, and nothing is printed or written. (A
    // sweep, so that a signal that comes later, during the work, exits with the same
    // code; before the constructor, inside the dynamic loader, no program can catch one.)
    let dir = TempDir::new("early-signal");
    std::fs::write(
        dir.path().join("long.toml"),
        "name = \"long\"\nmodes = \"all\"\n[ratio]\nexistence = 100000\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let bit = |sig: i32| 1u64 << (sig - 1);
    let (mut early, mut tries) = (0, 0);
    // (an early signal killed the process about once in 30 before the fix; 100 of them)
    while early < 100 && tries < 2000 {
        tries += 1;
        let (sig, code, name) = if tries % 2 == 0 {
            (libc::SIGINT, 130, "SIGINT")
        } else {
            (libc::SIGTERM, 143, "SIGTERM")
        };
        let mut child = Command::new(BIN)
            .args(["sweep", "long.toml", "--out", "out", "--threads", "1"])
            .current_dir(dir.path())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let pid = child.id();
        // the first moment the runtime is up: its SIGSEGV handler is installed
        let mut sent_early = None;
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            match caught(pid) {
                Some(c) if c & bit(libc::SIGSEGV) != 0 => {
                    sent_early = Some(c & bit(sig) == 0);
                    kill(&child, sig);
                    break;
                }
                Some(_) => {}
                None => break,
            }
        }
        assert!(sent_early.is_some(), "try {tries}: the run never started");
        let status = wait(&mut child);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(
            status.signal(),
            None,
            "try {tries}: {name} ended the process by the signal"
        );
        assert_eq!(status.code(), Some(code), "try {tries}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with(&format!("error: stopped by {name}")),
            "{err}"
        );
        assert!(o.stdout.is_empty(), "try {tries}: printed {:?}", o.stdout);
        assert!(
            !out.exists() || debris(&out).is_empty(),
            "{:?}",
            debris(&out)
        );
        assert!(!out.join("stability.parquet").exists());
        // (sent before the program's own handler was installed)
        early += usize::from(sent_early == Some(true));
    }
    assert!(
        early >= 10,
        "only {early} of {tries} signals arrived before main"
    );
}
