//! Fault tests of output folders against links, fifos and inputs (issue 27, items 1, 2,
//! 3, 8 and 13): a symbolic or hard link, a fifo or a folder where kirchhoff keeps its
//! lock (`.kirchhoff.lock`) or manifest (`kirchhoff-manifest.json`); a read-only
//! manifest; an input spec that an output would replace; and the shard folders (an
//! edited row count, a shard killed during its commit, a merge into the shards' dataset,
//! a full disk on the first shard). The contract: refused before any work with one line
//! naming the argument and the file (exit 2), nothing outside the folder touched, the
//! previous outputs byte for byte, no debris, never a hang.

mod common;

use common::{BIN, TempDir, ok, run, stderr, stdout};
use std::collections::BTreeMap;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A small zone map (well under a second): 20 ratios per mode, 4 end points.
const ZONES: &str = "name = \"small\"\n[ratio]\nexistence = 20\nend_points = 4\n";

/// A tiny sweep: two ratios of T_c.
const SWEEP: &str = "name = \"tiny\"\nmodes = [\"T_c\"]\n[ratio]\nvalues = [1.0, 2.0]\n";

/// Every entry below `dir` (relative path → file bytes, or a marker for a folder, a
/// link and its target, a fifo), hidden ones included.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut m = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(dir).unwrap().to_path_buf();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            let t = meta.file_type();
            if t.is_symlink() {
                let to = std::fs::read_link(&p).unwrap();
                m.insert(rel, format!("link -> {}", to.display()).into_bytes());
            } else if t.is_dir() {
                m.insert(rel, b"folder".to_vec());
                stack.push(p);
            } else if t.is_file() {
                m.insert(rel, std::fs::read(&p).unwrap());
            } else {
                m.insert(rel, b"special".to_vec());
            }
        }
    }
    m
}

/// Runs the binary in `dir`, killed after a generous bound (a fifo must never block a
/// run: a refusal takes milliseconds); `None` if it had to be killed.
fn run_bounded(dir: &Path, args: &[&str]) -> Option<Output> {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Some(child.wait_with_output().unwrap())
}

/// Asserts a refusal: exit 2, one line `error: …` containing every one of `names`.
fn refused(o: &Output, names: &[&str]) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    let lines: Vec<&str> = e.lines().collect();
    assert_eq!(lines.len(), 1, "one line expected: {e:?}");
    assert!(lines[0].starts_with("error: "), "{e:?}");
    for n in names {
        assert!(lines[0].contains(n), "{n} not named: {e:?}");
    }
    lines[0].to_string()
}

fn mkfifo(p: &Path) {
    let s = Command::new("mkfifo").arg(p).status().unwrap();
    assert!(s.success());
}

/// The hazards placed at a file kirchhoff keeps in an output folder; each gets the
/// folder `d` and a victim file outside it, and returns the word the refusal names.
const HAZARDS: [&str; 5] = ["symlink", "dangling", "hardlink", "fifo", "folder"];

fn place(hazard: &str, at: &Path, victim: &Path) -> &'static str {
    match hazard {
        "symlink" => {
            std::os::unix::fs::symlink(victim, at).unwrap();
            "symbolic link"
        }
        "dangling" => {
            std::os::unix::fs::symlink(victim.with_extension("absent"), at).unwrap();
            "symbolic link"
        }
        "hardlink" => {
            std::fs::hard_link(victim, at).unwrap();
            "hard links"
        }
        "fifo" => {
            mkfifo(at);
            "fifo"
        }
        "folder" => {
            std::fs::create_dir(at).unwrap();
            std::fs::write(at.join("x"), b"x").unwrap();
            "folder"
        }
        _ => unreachable!(),
    }
}

#[test]
fn fault_links_fifos_and_folders_at_the_lock_are_refused_and_their_targets_kept() {
    for hazard in HAZARDS {
        let dir = TempDir::new("lock-hazard");
        let d = dir.path();
        std::fs::write(d.join("z.toml"), ZONES).unwrap();
        std::fs::create_dir(d.join("out")).unwrap();
        let victim = d.join("victim.txt");
        std::fs::write(&victim, b"precious\n").unwrap();
        let word = place(hazard, &d.join("out/.kirchhoff.lock"), &victim);
        let before = snapshot(d);
        let o = run_bounded(d, &["zones", "z.toml", "--out", "out", "--no-plot"])
            .unwrap_or_else(|| panic!("{hazard}: the run blocked"));
        refused(&o, &["--out", ".kirchhoff.lock", word]);
        // nothing written through the link, nothing created at its target, no note
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious\n", "{hazard}");
        assert!(!victim.with_extension("absent").exists(), "{hazard}");
        assert!(snapshot(d) == before, "{hazard}: the folders changed");
    }
}

#[test]
fn fault_links_fifos_folders_and_read_only_manifests_are_refused_before_any_work() {
    for hazard in HAZARDS.iter().copied().chain(["read-only"]) {
        let dir = TempDir::new("manifest-hazard");
        let d = dir.path();
        std::fs::write(d.join("z.toml"), ZONES).unwrap();
        ok(d, &["zones", "z.toml", "--out", "out", "--no-plot"]);
        let manifest = d.join("out/kirchhoff-manifest.json");
        let victim = d.join("victim.json");
        std::fs::write(&victim, b"{\"mine\": true}\n").unwrap();
        let word = if hazard == "read-only" {
            std::fs::set_permissions(&manifest, std::fs::Permissions::from_mode(0o444)).unwrap();
            "read-only"
        } else {
            std::fs::remove_file(&manifest).unwrap();
            place(hazard, &manifest, &victim)
        };
        let before = snapshot(d);
        let o = run_bounded(d, &["zones", "z.toml", "--out", "out", "--no-plot"])
            .unwrap_or_else(|| panic!("{hazard}: the run blocked"));
        let line = refused(&o, &["--out", "kirchhoff-manifest.json", word]);
        // refused before any work: no table, no report renamed into place, no stage
        assert!(
            snapshot(d) == before,
            "{hazard}: the folders changed ({line})"
        );
        assert_eq!(
            std::fs::read(&victim).unwrap(),
            b"{\"mine\": true}\n",
            "{hazard}"
        );
        assert!(!victim.with_extension("absent").exists(), "{hazard}");
    }
}

#[test]
fn fault_a_spec_named_like_an_output_is_refused_before_any_work() {
    let dir = TempDir::new("spec-output");
    let d = dir.path();
    // the spec file named like the sweep's table, in the output folder
    std::fs::write(d.join("stability.parquet"), SWEEP).unwrap();
    let o = run_bounded(d, &["sweep", "stability.parquet", "--out", "."]).unwrap();
    refused(&o, &["--out", "stability.parquet", "spec"]);
    assert_eq!(
        std::fs::read(d.join("stability.parquet")).unwrap(),
        SWEEP.as_bytes()
    );
    let names: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["stability.parquet"], "nothing made");
    // the same file by another name (a hard link) and another path (`sub/..`)
    std::fs::create_dir(d.join("sub")).unwrap();
    std::fs::create_dir(d.join("out")).unwrap();
    std::fs::write(d.join("s.toml"), ZONES).unwrap();
    std::fs::hard_link(d.join("s.toml"), d.join("out/zones.parquet")).unwrap();
    let before = snapshot(d);
    let o = run_bounded(d, &["zones", "sub/../s.toml", "--out", "out", "--no-plot"]).unwrap();
    refused(&o, &["--out", "zones.parquet", "spec"]);
    assert!(snapshot(d) == before);
    // the spec elsewhere is fine
    std::fs::remove_file(d.join("out/zones.parquet")).unwrap();
    ok(d, &["zones", "s.toml", "--out", "out", "--no-plot"]);
    assert_eq!(std::fs::read(d.join("s.toml")).unwrap(), ZONES.as_bytes());
}

/// A small atlas: 2 bodies (one block), 2 work items when sharded.
const ATLAS: &str = "name = \"small\"\nmodes = \"all\"\n[body]\na = 1.0\nb = 0.8\n\
c = 0.6\nrho_s = 1.0\nrho_f = 1.0\n[ratio]\nexistence = 8\nend_points = 2\n[atlas]\n\
b_over_a = { values = [0.6, 0.8] }\nc_over_b = { values = [0.7] }\n";

/// A small ensemble of two members.
const ENSEMBLE: &str = "name = \"ens\"\nt_end = 5.0\nsamples = 51\n\
[targets]\np_dot_p = 4.0\nenergy = 1.5\nl_dot_p = 0.0\n\
[[member]]\nlabel = \"single\"\np = \"0,-?,0\"\nl = \"+?,0,0.02\"\n\
[[member]]\nlabel = \"other\"\np = \"-?,0,0\"\nl = \"0,+?,0.1\"\n";

/// Sets the top-level `rows` of shard `i`'s manifest to `rows`.
fn edit_rows(run: &Path, table0: &str, i: usize, rows: u64) {
    let p = run.join(format!("{table0}/shard={i:04}/_shard.json"));
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    m["rows"] = rows.into();
    std::fs::write(&p, serde_json::to_string_pretty(&m).unwrap()).unwrap();
}

#[test]
fn fault_an_edited_shard_row_count_is_inconsistent_for_every_kind() {
    let dir = TempDir::new("shard-rows");
    let d = dir.path();
    std::fs::write(d.join("a.toml"), ATLAS).unwrap();
    std::fs::write(d.join("e.toml"), ENSEMBLE).unwrap();
    std::fs::write(d.join("s.toml"), SWEEP).unwrap();
    for (cmd, spec, table0) in [
        ("atlas", "a.toml", "atlas-bodies"),
        ("ensemble", "e.toml", "ens"),
        ("sweep", "s.toml", "stability"),
    ] {
        let run_dir = format!("run-{cmd}");
        ok(
            d,
            &[
                cmd, spec, "--out", &run_dir, "--shards", "2", "--shard", "0-1",
            ],
        );
        ok(d, &["status", &run_dir]);
        let p = d
            .join(&run_dir)
            .join(format!("{table0}/shard=0000/_shard.json"));
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let rows = m["rows"].as_u64().unwrap();
        edit_rows(&d.join(&run_dir), table0, 0, rows + 1);
        let o = run(d, &["status", &run_dir]);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {}", stdout(&o));
        assert!(
            stdout(&o).contains("shard 0: inconsistent"),
            "{cmd}: {}",
            stdout(&o)
        );
        let o = run(d, &["merge", &run_dir]);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        assert!(stderr(&o).contains("not complete"), "{cmd}: {}", stderr(&o));
        assert!(!d.join(&run_dir).join("merged").exists(), "{cmd}");
        // recomputed, it is done again
        let out = ok(
            d,
            &[
                cmd, spec, "--out", &run_dir, "--shards", "2", "--shard", "0",
            ],
        );
        assert!(out.contains("shard 0 of 2: wrote"), "{cmd}: {out}");
        ok(d, &["status", &run_dir]);
    }
}

#[test]
fn fault_an_atlas_shard_killed_during_its_commit_is_absent_then_completed() {
    let dir = TempDir::new("shard-commit");
    let d = dir.path();
    std::fs::write(d.join("a.toml"), ATLAS).unwrap();
    ok(
        d,
        &[
            "atlas", "a.toml", "--out", "full", "--shards", "2", "--shard", "0-1",
        ],
    );
    ok(d, &["merge", "full"]);
    let want = snapshot(&d.join("full/merged"));
    // what a kill leaves at two moments of shard 0's commit: (a) after the other tables'
    // folders were renamed, before its manifest's folder; (b) inside that folder, after
    // the part, before the manifest (the seal, renamed last)
    for moment in ["other tables moved", "part moved"] {
        let _ = std::fs::remove_dir_all(d.join("run"));
        ok(
            d,
            &[
                "atlas", "a.toml", "--out", "run", "--shards", "2", "--shard", "0-1",
            ],
        );
        let mdir = d.join("run/atlas-bodies/shard=0000");
        let stage = mdir.join(".kirchhoff-stage-999999-0");
        std::fs::create_dir(&stage).unwrap();
        for e in std::fs::read_dir(&mdir).unwrap() {
            let e = e.unwrap();
            let n = e.file_name().to_string_lossy().into_owned();
            let keep_in_place = moment == "part moved" && n == "part.parquet";
            if !n.starts_with(".kirchhoff") && !keep_in_place {
                std::fs::rename(e.path(), stage.join(&n)).unwrap();
            }
        }
        std::fs::write(stage.join(".kirchhoff-commit"), b"_shard.json").unwrap();
        let o = run(d, &["status", "run"]);
        assert_eq!(o.status.code(), Some(1), "{moment}");
        let text = stdout(&o);
        assert!(
            text.contains("1 done")
                && text.contains("1 missing")
                && text.contains("0 inconsistent"),
            "{moment}: {text}"
        );
        // the next task into the folder completes the commit: done, merged as before
        let out = ok(
            d,
            &[
                "atlas", "a.toml", "--out", "run", "--shards", "2", "--shard", "0",
            ],
        );
        assert!(out.contains("already done"), "{moment}: {out}");
        ok(d, &["status", "run"]);
        ok(d, &["merge", "run"]);
        let got = snapshot(&d.join("run/merged"));
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>(),
            "{moment}"
        );
    }
}

#[test]
fn fault_a_merge_into_the_shards_dataset_is_refused() {
    let dir = TempDir::new("merge-dataset");
    let d = dir.path();
    std::fs::write(d.join("s.toml"), SWEEP).unwrap();
    ok(
        d,
        &[
            "sweep", "s.toml", "--out", "run", "--shards", "2", "--shard", "0-1",
        ],
    );
    let before = snapshot(d);
    for out in [
        "run/stability",
        "run/stability/",
        "run/./stability",
        "run/stability/x/y",
    ] {
        let o = run(d, &["merge", "run", "--out", out]);
        refused(&o, &["--out", "dataset"]);
        assert!(snapshot(d) == before, "{out}");
    }
    // beside the dataset is fine
    ok(d, &["merge", "run", "--out", "run"]);
    assert!(d.join("run/stability.parquet").is_file());
}

/// Mounts a tmpfs of `kb` kB at `at`; false if not permitted (not root).
fn mount_tmpfs(at: &Path, kb: u64) -> bool {
    std::fs::create_dir_all(at).unwrap();
    Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={kb}k"), "tmpfs"])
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
fn fault_a_full_disk_on_the_first_shard_leaves_no_run_description() {
    let dir = TempDir::new("shard-full");
    let at = dir.path().join("disk");
    // 16 kB: room for the spec and run.json (4 kB pages), not for the shard's table
    if !mount_tmpfs(&at, 16) {
        eprintln!("skipped: mounting a tmpfs needs root");
        return;
    }
    let _m = Mount(at.clone());
    std::fs::write(at.join("z.toml"), ZONES).unwrap();
    let spec_only = snapshot(&at);
    for out in ["run", "run"] {
        let o = run(
            &at,
            &[
                "sweep", "z.toml", "--out", out, "--shards", "2", "--shard", "0",
            ],
        );
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("No space left on device"),
            "{}",
            stderr(&o)
        );
        assert!(snapshot(&at) == spec_only, "{:?}", snapshot(&at).keys());
    }
    // an existing run folder stays, empty
    std::fs::create_dir(at.join("run")).unwrap();
    let o = run(
        &at,
        &[
            "sweep", "z.toml", "--out", "run", "--shards", "2", "--shard", "0",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(std::fs::read_dir(at.join("run")).unwrap().count(), 0);
}
