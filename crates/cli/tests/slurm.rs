//! `kirchhoff slurm` (issue 13): the generated job array and merge scripts, run here by
//! bash as Slurm would run them (one task per shard, one task lost and resubmitted from
//! `status --array-only`, then the merge); refusals with exit 2 and nothing written.

mod common;

use common::{BIN, TempDir, run};
use std::path::Path;
use std::process::{Command, Output};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn spec(dir: &Path, name: &str, n: usize) -> String {
    std::fs::write(
        dir.join(format!("{name}.toml")),
        format!(
            "name = \"{name}\"\nmodes = \"all\"\n[ratio]\nexistence = {n}\n\
             [tolerances]\nrtol = 1e-10\n[output]\ndir = \"out-{name}\"\n"
        ),
    )
    .unwrap();
    format!("{name}.toml")
}

/// Runs a generated script with bash, as a task of the array would run it.
fn task(script: &Path, index: Option<usize>) -> Output {
    let mut c = Command::new("bash");
    c.arg(script).env("SLURM_CPUS_PER_TASK", "1");
    if let Some(i) = index {
        c.env("SLURM_ARRAY_TASK_ID", i.to_string());
    }
    c.output().unwrap()
}

#[test]
fn the_generated_scripts_run_every_shard_resubmit_the_missing_and_merge() {
    let t = TempDir::new("slurm-scripts");
    let s = spec(t.path(), "small", 300);
    let o = run(
        t.path(),
        &[
            "slurm",
            &s,
            "--shards",
            "4",
            "--array-parallelism",
            "2",
            "--time",
            "1:30:00",
            "--partition",
            "debug",
            "--cpus-per-task",
            "2",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let root = std::fs::canonicalize(t.path()).unwrap();
    let runp = std::path::absolute(t.path().join("out-small")).unwrap();
    let dir = runp.join("slurm");
    let script = dir.join("run.sbatch");
    let merge = dir.join("merge.sbatch");
    let text = std::fs::read_to_string(&script).unwrap();
    let bin = std::fs::canonicalize(BIN).unwrap();
    for line in [
        "#SBATCH --array=0-3%2".to_string(),
        "#SBATCH --cpus-per-task=2".into(),
        "#SBATCH --time=01:30:00".into(),
        "#SBATCH --partition=debug".into(),
        "#SBATCH --requeue".into(),
        "#SBATCH --signal=B:USR1@120".into(),
        "#SBATCH --job-name=kirchhoff-small".into(),
        format!("#SBATCH --output={}/shard-%A_%a.log", dir.display()),
    ] {
        assert!(text.lines().any(|l| l == line), "{line} missing:\n{text}");
    }
    assert!(
        text.contains(&format!(
            "exec {} sweep {} --out {} --shards 4",
            bin.display(),
            root.join("small.toml").display(),
            runp.display()
        )),
        "{text}"
    );
    assert!(text.contains("--threads \"${SLURM_CPUS_PER_TASK:-1}\""));
    let mtext = std::fs::read_to_string(&merge).unwrap();
    assert!(mtext.contains(&format!("exec {} merge {}", bin.display(), runp.display())));
    // the printed commands
    let line = |label: &str| {
        out.lines()
            .find_map(|l| l.strip_prefix(label))
            .unwrap_or_else(|| panic!("no {label} in {out}"))
            .trim()
            .to_string()
    };
    assert_eq!(
        line("submit:"),
        format!(
            "jid=$(sbatch --parsable {}) && sbatch --dependency=afterok:$jid {}",
            script.display(),
            merge.display()
        )
    );
    assert!(
        line("resubmit:").contains("--array-only) && jid=$(sbatch --parsable --array=\"$todo%2\"")
    );
    for f in [&script, &merge] {
        let o = Command::new("bash").arg("-n").arg(f).output().unwrap();
        assert!(
            o.status.success(),
            "bash -n {}: {}",
            f.display(),
            stderr(&o)
        );
    }

    // the tasks, one lost (never ran)
    for i in [0, 2, 3] {
        let o = task(&script, Some(i));
        assert!(o.status.success(), "task {i}: {}", stderr(&o));
        assert!(stdout(&o).contains(&format!("shard {i} of 4: wrote")));
    }
    let o = run(t.path(), &["status", "out-small", "--array-only"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o), "1\n");
    // the merge refuses the incomplete run, naming what is missing
    let o = task(&merge, None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--array=1"), "{}", stderr(&o));
    // resubmitted: the task and a rerun of a done one
    for i in [1, 0] {
        assert!(task(&script, Some(i)).status.success());
    }
    let o = run(t.path(), &["status", "out-small", "--array-only"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(stdout(&o), "");
    assert!(stderr(&o).contains("nothing to resubmit"), "{}", stderr(&o));
    let merged = task(&merge, None);
    assert!(merged.status.success(), "{}", stderr(&merged));
    assert!(runp.join("merged/stability.parquet").is_file());
    let o = run(t.path(), &["sweep", &s, "--out", "single"]);
    assert!(o.status.success());
    let rows = |s: String| {
        s.split_whitespace()
            .skip_while(|w| *w != "wrote")
            .nth(1)
            .unwrap()
            .to_string()
    };
    assert_eq!(rows(stdout(&merged)), rows(stdout(&o)));
}

#[test]
fn a_custom_script_path_puts_the_merge_script_and_logs_beside_it() {
    let t = TempDir::new("slurm-script-path");
    let s = spec(t.path(), "p", 50);
    let o = run(
        t.path(),
        &[
            "slurm",
            &s,
            "--shards",
            "1",
            "--script",
            "jobs/p.sbatch",
            "--out",
            "r",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let jobs = std::path::absolute(t.path().join("jobs")).unwrap();
    let text = std::fs::read_to_string(jobs.join("p.sbatch")).unwrap();
    assert!(text.contains("#SBATCH --array=0\n"), "{text}");
    assert!(!text.contains("--time") && !text.contains("--partition"));
    assert!(text.contains(&format!("--output={}/shard-%A_%a.log", jobs.display())));
    assert!(jobs.join("merge.sbatch").is_file());
    assert!(
        !t.path().join("r").exists(),
        "the run folder is the shards' to make"
    );
}

#[test]
fn bad_arguments_are_refused_in_one_line_with_nothing_written() {
    let t = TempDir::new("slurm-refusals");
    let s = spec(t.path(), "a", 50);
    let other = spec(t.path(), "b", 60);
    std::fs::write(t.path().join("afile"), "x").unwrap();
    // a run folder of spec a
    let o = run(
        t.path(),
        &[
            "sweep", &s, "--out", "runa", "--shards", "2", "--shard", "0",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let before = t.entries();
    let cases: &[(&[&str], &str)] = &[
        (&["--shards", "0"], "--shards: 0"),
        (&["--shards", "1002"], "--shards: 1002"),
        (
            &["--shards", "4", "--array-parallelism", "0"],
            "--array-parallelism: 0",
        ),
        (
            &["--shards", "4", "--time", "00:01:00"],
            "--time: 00:01:00 is shorter",
        ),
        (&["--shards", "4", "--time", "2h"], "--time: '2h'"),
        (
            &["--shards", "4", "--partition", "a b"],
            "--partition: 'a b'",
        ),
        (
            &["--shards", "4", "--cpus-per-task", "0"],
            "--cpus-per-task: 0",
        ),
        (&["--shards", "4", "--out", "afile"], "--out: "),
        (
            &["--shards", "4", "--script", "x/merge.sbatch"],
            "--script: ",
        ),
        (
            &["--shards", "4", "--script", "my jobs/run.sbatch"],
            "--script: the folder",
        ),
        (
            &["--shards", "4", "--script", "afile/run.sbatch"],
            "--script: ",
        ),
        (&["--shards", "3", "--out", "runa"], "--shards: "),
    ];
    for (extra, want) in cases {
        let mut args = vec!["slurm", s.as_str()];
        args.extend_from_slice(extra);
        let o = run(t.path(), &args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{args:?}: {e}");
        assert!(e.contains(want), "{args:?}: {e}");
        assert_eq!(t.entries(), before, "{args:?} wrote something");
    }
    for (args, want) in [
        (
            vec!["slurm", other.as_str(), "--shards", "2", "--out", "runa"],
            "different spec",
        ),
        (
            vec!["slurm", "missing.toml", "--shards", "2"],
            "missing.toml",
        ),
    ] {
        let o = run(t.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
        assert_eq!(t.entries(), before, "{args:?} wrote something");
    }
    assert!(!t.path().join("runa/slurm").exists());
}

#[test]
fn the_scripts_of_an_atlas_and_an_ensemble_run_their_shards_and_merge() {
    let t = TempDir::new("slurm-kinds");
    std::fs::write(
        t.path().join("a.toml"),
        "name = \"tiny\"\nmodes = \"all\"\n[ratio]\nexistence = 30\nend_points = 12\n\
         [atlas]\nb_over_a = { values = [0.5, 0.8] }\nc_over_b = { values = [0.5, 0.8] }\n\
         [output]\ndir = \"out-atlas\"\n",
    )
    .unwrap();
    std::fs::write(
        t.path().join("e.toml"),
        "name = \"ens\"\nt_end = 5.0\nsamples = 11\n[targets]\np_dot_p = 4.0\nenergy = 1.5\n\
         l_dot_p = 0.0\n[[member]]\np = \"-?,0,0\"\nl = \"0,+?,0\"\nvary = \"l_c\"\n\
         grid = { linspace = [0.1, 0.5, 3] }\n",
    )
    .unwrap();
    // an ensemble names no run folder: --out is needed (one line, exit 2)
    let o = run(t.path(), &["slurm", "e.toml", "--shards", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).starts_with("error: --out: "), "{}", stderr(&o));
    for (spec, out, cmd, merged) in [
        ("a.toml", None, "atlas", "atlas-zones.parquet"),
        ("e.toml", Some("out-ens"), "ensemble", "ens.parquet"),
    ] {
        let mut args = vec!["slurm", spec, "--shards", "2"];
        if let Some(o) = out {
            args.extend(["--out", o]);
        }
        let o = run(t.path(), &args);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stdout(&o).contains(&format!("shards of the {cmd} (")),
            "{}",
            stdout(&o)
        );
        let runp = t.path().join(out.unwrap_or("out-atlas"));
        let script = runp.join("slurm/run.sbatch");
        let text = std::fs::read_to_string(&script).unwrap();
        assert!(text.contains(&format!("kirchhoff {cmd} ")), "{text}");
        for i in 0..2 {
            let o = task(&script, Some(i));
            assert!(o.status.success(), "{cmd} {i}: {}", stderr(&o));
        }
        let o = task(&runp.join("slurm/merge.sbatch"), None);
        assert!(o.status.success(), "{cmd}: {}", stderr(&o));
        assert!(runp.join("merged").join(merged).is_file());
    }
}
