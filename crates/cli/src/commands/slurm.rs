//! `kirchhoff slurm SPEC --shards K`: writes a ready `sbatch` job array that runs the
//! `K` shards (one per task) of a sweep, an atlas or an ensemble (the spec's kind: an
//! `[atlas]` table makes an atlas, `t_end` or `[[member]]` an ensemble) and a second
//! script that merges them as a dependent job, and prints the commands that submit,
//! watch and resubmit them.
//!
//! The scripts hold absolute paths (the binary that wrote them, the spec, the run folder),
//! so they can be submitted from anywhere. Each task `exec`s
//! `kirchhoff COMMAND SPEC --out RUN --shards K --shard $SLURM_ARRAY_TASK_ID`, so that the
//! shard is the batch shell itself and receives the `USR1` that `--signal=B:USR1@120`
//! sends before the time limit: it stops cleanly (staged files removed, exit 138) and
//! `kirchhoff status` lists it. `--requeue` lets Slurm requeue a task after a node failure
//! or preemption; a requeued or resubmitted task skips a shard whose manifest verifies.

use crate::usage;
use anyhow::Result;
use kirchhoff_sweep::atlas::AtlasPlan;
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::shard::{read_run, spec_hash};
use kirchhoff_sweep::spec::SpecFile;
use std::path::{Path, PathBuf};

/// The most tasks of one job array (Slurm's default `MaxArraySize` is 1001: indices
/// 0 ..= 1000).
pub const MAX_ARRAY: usize = 1001;
/// Seconds before the time limit at which Slurm sends `USR1` to a task.
pub const SIGNAL_LEAD: u64 = 120;
/// The shortest `--time` accepted: the warning comes [`SIGNAL_LEAD`] seconds before the
/// limit, and Slurm may send it up to a minute early.
pub const MIN_TIME: u64 = 300;
/// The file name of the merge script, written beside the job array's script.
pub const MERGE_SCRIPT: &str = "merge.sbatch";

/// Arguments of `kirchhoff slurm`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The spec (TOML) of a sweep, an atlas or an ensemble.
    pub spec: PathBuf,
    /// Number of shards, one task of the job array each (1 ..= 1001, Slurm's default
    /// MaxArraySize).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub shards: usize,
    /// At most this many tasks running at once (`--array=0-(K-1)%N`; default: no limit).
    #[arg(long = "array-parallelism", allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub array_parallelism: Option<usize>,
    /// Time limit of each task: [D-]HH:MM:SS, MM, MM:SS, D-HH or D-HH:MM, at least
    /// 00:05:00 (default: the partition's).
    #[arg(long, allow_hyphen_values = true)]
    pub time: Option<String>,
    /// The partition (default: the cluster's default partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Cores of each task, used by the shard's threads (`--threads $SLURM_CPUS_PER_TASK`).
    #[arg(long = "cpus-per-task", default_value_t = 1, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub cpus_per_task: usize,
    /// The run folder (default: the spec's output.dir).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The job array's script (default: RUN/slurm/run.sbatch); `merge.sbatch` and the
    /// tasks' logs go beside it.
    #[arg(long)]
    pub script: Option<PathBuf>,
}

/// Everything the two scripts are made of, validated; paths absolute.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// The job name (`kirchhoff-` and the spec's name).
    pub name: String,
    /// The kirchhoff binary.
    pub binary: PathBuf,
    /// The spec file.
    pub spec: PathBuf,
    /// The run folder.
    pub run: PathBuf,
    /// The folder of the scripts and logs.
    pub dir: PathBuf,
    /// The number of shards (= array tasks).
    pub shards: usize,
    /// The subcommand each task runs (`sweep`, `atlas`, `ensemble`).
    pub command: String,
    /// The number of work items (for the header comment).
    pub points: usize,
    /// What the items are (`points`, `bodies and traced families`, `members`).
    pub items: String,
    /// `%N` of `--array`.
    pub parallelism: Option<usize>,
    /// `--time`, normalised to `[D-]HH:MM:SS`.
    pub time: Option<String>,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--cpus-per-task`.
    pub cpus: usize,
}

/// Parses a Slurm time limit (`MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM`,
/// `D-HH:MM:SS`) into seconds; `None` for anything else.
pub fn parse_time(s: &str) -> Option<u64> {
    let num = |t: &str| -> Option<u64> {
        if t.is_empty() || t.len() > 9 || !t.bytes().all(|b| b.is_ascii_digit()) {
            None
        } else {
            t.parse().ok()
        }
    };
    let (days, rest) = match s.split_once('-') {
        Some((d, r)) => (Some(num(d)?), r),
        None => (None, s),
    };
    let f: Vec<u64> = rest.split(':').map(num).collect::<Option<_>>()?;
    let (h, m, sec) = match (days.is_some(), f.as_slice()) {
        (false, [m]) => (0, *m, 0),
        (false, [m, s]) => (0, *m, *s),
        (_, [h, m, s]) => (*h, *m, *s),
        (true, [h]) => (*h, 0, 0),
        (true, [h, m]) => (*h, *m, 0),
        _ => return None,
    };
    if f.len() > 1 && (sec > 59 || ((f.len() == 3 || days.is_some()) && m > 59)) {
        return None;
    }
    if days.is_some() && h > 23 {
        return None;
    }
    Some(days.unwrap_or(0) * 86_400 + h * 3600 + m * 60 + sec)
}

/// Seconds as `HH:MM:SS`, or `D-HH:MM:SS` from one day on.
pub fn format_time(secs: u64) -> String {
    let (d, h, m, s) = (secs / 86_400, secs / 3600 % 24, secs / 60 % 60, secs % 60);
    if d > 0 {
        format!("{d}-{h:02}:{m:02}:{s:02}")
    } else {
        format!("{h:02}:{m:02}:{s:02}")
    }
}

/// Quotes a word for the shell (only when it needs it).
pub fn sh_quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+,:=@%".contains(&b));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// A path as text for a script: valid UTF-8 without control characters.
fn path_text(p: &Path, arg: &str) -> Result<String> {
    let s = p.to_str().ok_or_else(|| {
        usage(format!(
            "{arg}: '{}' is not valid UTF-8: a job script cannot name it",
            p.display()
        ))
    })?;
    if s.chars().any(char::is_control) {
        return Err(usage(format!(
            "{arg}: '{}' has a control character: a job script cannot name it",
            s.escape_debug()
        )));
    }
    Ok(s.to_string())
}

/// `p` made absolute against the current folder (without resolving links).
fn absolute(p: &Path, arg: &str) -> Result<PathBuf> {
    std::path::absolute(p).map_err(|e| {
        usage(format!(
            "{arg}: cannot make '{}' absolute: {e}",
            p.display()
        ))
    })
}

impl Job {
    fn header(&self) -> String {
        format!(
            "# Written by `kirchhoff slurm` (kirchhoff {}, commit {}).\n",
            kirchhoff_sweep::provenance::VERSION,
            kirchhoff_sweep::provenance::GIT_COMMIT
        )
    }

    fn common_directives(&self, out: &mut String) {
        if let Some(t) = &self.time {
            out.push_str(&format!("#SBATCH --time={t}\n"));
        }
        if let Some(p) = &self.partition {
            out.push_str(&format!("#SBATCH --partition={p}\n"));
        }
    }

    fn bin(&self) -> String {
        sh_quote(self.binary.to_str().unwrap_or_default())
    }

    fn path(p: &Path) -> String {
        sh_quote(p.to_str().unwrap_or_default())
    }

    /// The `--array=` value: `0-(K-1)` and `%N` when limited.
    pub fn array(&self) -> String {
        let range = if self.shards == 1 {
            "0".to_string()
        } else {
            format!("0-{}", self.shards - 1)
        };
        match self.parallelism {
            Some(n) => format!("{range}%{n}"),
            None => range,
        }
    }

    /// The job array's script: one shard per task.
    pub fn run_sbatch(&self) -> String {
        let mut s = String::from("#!/bin/bash\n");
        s.push_str(&self.header());
        s.push_str(&format!(
            "# The {} shards ({} {}) of the {} {} into the run folder {},\n\
             # one shard per task of a job array. Submit it with merge.sbatch (printed by\n\
             # `kirchhoff slurm`); `kirchhoff status RUN` lists what is missing.\n",
            self.shards,
            self.points,
            self.items,
            self.command,
            self.spec.display(),
            self.run.display()
        ));
        s.push_str(&format!("#SBATCH --job-name={}\n", self.name));
        s.push_str(&format!("#SBATCH --array={}\n", self.array()));
        s.push_str("#SBATCH --nodes=1\n#SBATCH --ntasks=1\n");
        s.push_str(&format!("#SBATCH --cpus-per-task={}\n", self.cpus));
        self.common_directives(&mut s);
        s.push_str("#SBATCH --requeue\n");
        s.push_str(&format!("#SBATCH --signal=B:USR1@{SIGNAL_LEAD}\n"));
        s.push_str("#SBATCH --open-mode=append\n");
        s.push_str(&format!(
            "#SBATCH --output={}/shard-%A_%a.log\n",
            self.dir.display()
        ));
        s.push_str(&format!(
            "\n# exec: the shard is the batch shell itself, so it receives the USR1 that Slurm\n\
             # sends {SIGNAL_LEAD} s before the time limit and stops cleanly (staged files removed,\n\
             # exit 138). A shard whose manifest verifies is skipped (requeue, resubmission).\n\
             exec {} {} {} --out {} --shards {} \\\n    \
             --shard \"$SLURM_ARRAY_TASK_ID\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
            self.bin(),
            self.command,
            Self::path(&self.spec),
            Self::path(&self.run),
            self.shards
        ));
        s
    }

    /// The merge script, to be submitted with `--dependency=afterok:JOBID`.
    pub fn merge_sbatch(&self) -> String {
        let mut s = String::from("#!/bin/bash\n");
        s.push_str(&self.header());
        s.push_str(&format!(
            "# Merges the {} shards of {} into RUN/merged/stability.parquet once the job\n\
             # array has succeeded (submit with --dependency=afterok:JOBID; a failed shard\n\
             # cancels it: resubmit the missing shards, then this script).\n",
            self.shards,
            self.run.display()
        ));
        s.push_str(&format!("#SBATCH --job-name={}-merge\n", self.name));
        s.push_str("#SBATCH --nodes=1\n#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n");
        self.common_directives(&mut s);
        s.push_str("#SBATCH --kill-on-invalid-dep=yes\n");
        s.push_str(&format!(
            "#SBATCH --output={}/merge-%j.log\n",
            self.dir.display()
        ));
        s.push_str(&format!(
            "\nexec {} merge {}\n",
            self.bin(),
            Self::path(&self.run)
        ));
        s
    }

    /// The commands to type: submit, status, resubmit (label, command).
    pub fn commands(&self, run_script: &Path) -> [(&'static str, String); 3] {
        let run = Self::path(run_script);
        let merge = Self::path(&self.dir.join(MERGE_SCRIPT));
        let status = format!("{} status {}", self.bin(), Self::path(&self.run));
        let throttle = self
            .parallelism
            .map(|n| format!("%{n}"))
            .unwrap_or_default();
        [
            (
                "submit",
                format!(
                    "jid=$(sbatch --parsable {run}) && sbatch --dependency=afterok:$jid {merge}"
                ),
            ),
            ("status", status.clone()),
            (
                "resubmit",
                format!(
                    "todo=$({status} --array-only) && jid=$(sbatch --parsable \
                     --array=\"$todo{throttle}\" {run}) && sbatch --dependency=afterok:$jid {merge}"
                ),
            ),
        ]
    }
}

/// A Slurm name (job name, partition): letters, digits and `_.-` (and `,` between the
/// partitions of a list).
fn check_name(arg: &str, s: &str, list: bool) -> Result<String> {
    let ok = !s.is_empty()
        && s.len() <= 200
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"_.-".contains(&b) || (list && b == b','));
    if ok {
        Ok(s.to_string())
    } else {
        Err(usage(format!(
            "{arg}: '{}': allowed letters, digits and _ . -{}",
            s.escape_debug(),
            if list { " (a list: a,b)" } else { "" }
        )))
    }
}

/// What the spec is: its command, name, work items and run folder, and its spec hash.
struct Target {
    command: &'static str,
    name: String,
    items: usize,
    unit: &'static str,
    out_dir: PathBuf,
    spec_hash: String,
}

/// Reads the spec as the command its kind names (see the module docs).
fn target(args: &Args) -> Result<Target> {
    let text = kirchhoff_sweep::spec::read_spec(&args.spec)?;
    match kirchhoff_sweep::shard::spec_kind(&text) {
        "atlas" => {
            let spec = SpecFile::parse(&args.spec, text)?;
            let plan = AtlasPlan::from_spec(&spec, args.out.clone())?;
            plan.check_shardable(&spec)?;
            let info = kirchhoff_sweep::atlas::shard::run_info(&plan, &spec.text, 1);
            Ok(Target {
                command: "atlas",
                name: plan.template.name.clone(),
                items: info.points,
                unit: "bodies and traced families",
                out_dir: plan.template.out_dir.clone(),
                spec_hash: info.spec_hash,
            })
        }
        "ensemble" => {
            use kirchhoff_sweep::ensemble::{parse_spec, plan, shard_run_info};
            let spec = parse_spec(&args.spec, &text)?;
            spec.validate(&args.spec, &text)?;
            let body = spec.body(&args.spec, &text)?;
            let name = spec.output_name(&args.spec, &text)?;
            let planned = plan(&args.spec, &text, &spec, &body)?;
            let out_dir = args.out.clone().ok_or_else(|| {
                usage("--out: an ensemble spec names no output folder: give the run folder")
            })?;
            let info = shard_run_info(&text, &spec, &body, &planned, &name, 1);
            Ok(Target {
                command: "ensemble",
                name,
                items: info.points,
                unit: "members",
                out_dir,
                spec_hash: info.spec_hash,
            })
        }
        _ => {
            let spec_file = SpecFile::parse(&args.spec, text)?;
            crate::shared::spec::refuse_zones(&spec_file)?;
            let plan = Plan::from_spec(&spec_file, args.out.clone())?;
            if plan.point_count() == 0 {
                return Err(spec_file
                    .error_at(
                        None,
                        "modes",
                        "no points: none of the modes exists for the body (an empty existence \
                         range)",
                    )
                    .into());
            }
            Ok(Target {
                command: "sweep",
                name: plan.name.clone(),
                items: plan.point_count(),
                unit: "points",
                out_dir: plan.out_dir.clone(),
                spec_hash: spec_hash(&plan),
            })
        }
    }
}

/// Where the scripts' place came from, for errors about it: `--script`, or the run folder
/// they go under by default (`--out`, or the spec's `output.dir`).
fn script_arg(args: &Args) -> &'static str {
    match (&args.script, &args.out) {
        (Some(_), _) => "--script",
        (None, Some(_)) => "--out",
        (None, None) => "the spec's output.dir",
    }
}

/// Validates the arguments into a [`Job`] and the script path, touching nothing.
pub fn job(args: &Args) -> Result<(Job, PathBuf)> {
    if args.shards == 0 || args.shards > MAX_ARRAY {
        // one limit, stated once: the job array's (below the limit of a sharded run)
        return Err(usage(format!(
            "--shards: {}: a job array has at most {MAX_ARRAY} tasks (Slurm's default \
             MaxArraySize), one shard each: allowed 1 ..= {MAX_ARRAY}",
            args.shards
        )));
    }
    if let Some(n) = args.array_parallelism
        && !(1..=MAX_ARRAY).contains(&n)
    {
        return Err(usage(format!(
            "--array-parallelism: {n}: allowed 1 ..= {MAX_ARRAY}"
        )));
    }
    if !(1..=4096).contains(&args.cpus_per_task) {
        return Err(usage(format!(
            "--cpus-per-task: {}: allowed 1 ..= 4096",
            args.cpus_per_task
        )));
    }
    let time = match &args.time {
        None => None,
        Some(t) => {
            let secs = parse_time(t).ok_or_else(|| {
                usage(format!(
                    "--time: '{}': expected HH:MM:SS, D-HH:MM:SS, MM, MM:SS, D-HH or D-HH:MM",
                    t.escape_debug()
                ))
            })?;
            if secs < MIN_TIME {
                return Err(usage(format!(
                    "--time: {t} is shorter than {}: a task is warned {SIGNAL_LEAD} s before \
                     its limit (Slurm may send it a minute early)",
                    format_time(MIN_TIME)
                )));
            }
            Some(format_time(secs))
        }
    };
    let partition = match &args.partition {
        None => None,
        Some(p) => Some(check_name("--partition", p, true)?),
    };
    let target = target(args)?;
    let spec = std::fs::canonicalize(&args.spec).map_err(|e| {
        usage(format!(
            "SPEC: cannot resolve '{}': {}",
            args.spec.display(),
            kirchhoff_sweep::error::os_message(&e)
        ))
    })?;
    path_text(&spec, "SPEC")?;
    let out_arg = if args.out.is_some() {
        "--out"
    } else {
        "the spec's output.dir"
    };
    let run = absolute(&target.out_dir, out_arg)?;
    path_text(&run, out_arg)?;
    if run.exists() && !run.is_dir() {
        return Err(usage(format!(
            "{out_arg}: '{}' is a file, not a folder",
            run.display()
        )));
    }
    if let Some(have) = read_run(&run)? {
        let hash = target.spec_hash.clone();
        if have.spec_hash != hash {
            return Err(usage(format!(
                "{out_arg}: '{}' holds a run of a different spec (hash {} there, {} here): \
                 use another folder",
                run.display(),
                &have.spec_hash[..12.min(have.spec_hash.len())],
                &hash[..12]
            )));
        }
        if have.shards != args.shards {
            return Err(usage(format!(
                "--shards: '{}' is a run of {} shards, not {}",
                run.display(),
                have.shards,
                args.shards
            )));
        }
    }
    let script_arg = script_arg(args);
    let script = match &args.script {
        Some(s) => absolute(s, "--script")?,
        None => run.join("slurm").join("run.sbatch"),
    };
    let script_text = path_text(&script, script_arg)?;
    let (dir, file) = match (script.parent(), script.file_name()) {
        (Some(d), Some(f)) if !script_text.ends_with('/') => (d.to_path_buf(), f),
        _ => {
            return Err(usage(format!(
                "{script_arg}: '{script_text}' is not a file name"
            )));
        }
    };
    if file == MERGE_SCRIPT {
        return Err(usage(format!(
            "{script_arg}: '{script_text}': {MERGE_SCRIPT} is the merge script's name, written \
             beside it: choose another"
        )));
    }
    let dir_text = path_text(&dir, script_arg)?;
    if let Some(c) = dir_text
        .chars()
        .find(|c| c.is_whitespace() || "%'\"\\$`".contains(*c))
    {
        return Err(usage(format!(
            "{script_arg}: the folder '{dir_text}' has {c:?}, which an #SBATCH --output line \
             cannot hold (the logs go there): choose another folder"
        )));
    }
    let binary = std::env::current_exe()
        .map_err(|e| anyhow::anyhow!("cannot find the kirchhoff binary's path: {e}"))?;
    path_text(&binary, "the kirchhoff binary")?;
    let name: String = target
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "_.-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .take(64)
        .collect();
    let job = Job {
        name: format!("kirchhoff-{name}"),
        binary,
        spec,
        run,
        dir,
        shards: args.shards,
        command: target.command.into(),
        points: target.items,
        items: target.unit.into(),
        parallelism: args.array_parallelism,
        time,
        partition,
        cpus: args.cpus_per_task,
    };
    Ok((job, script))
}

/// Runs `kirchhoff slurm`.
pub fn run(args: Args) -> Result<()> {
    let (job, script) = job(&args)?;
    let mut outputs = OutputPlan::new("slurm");
    let name = script.file_name().unwrap_or_default().to_string_lossy();
    let hr = outputs.file_in(&job.dir, &name, script_arg(&args))?;
    let hm = outputs.file_in(&job.dir, MERGE_SCRIPT, script_arg(&args))?;
    let set = crate::args::open_outputs(outputs)?;
    set.write_file(hr, job.run_sbatch().as_bytes())?;
    set.write_file(hm, job.merge_sbatch().as_bytes())?;
    crate::args::commit_outputs(set)?;
    println!(
        "wrote {} (a job array of {} shards of the {} ({} {}){}) and {}",
        script.display(),
        job.shards,
        job.command,
        job.points,
        job.items,
        job.parallelism
            .map(|n| format!(", {n} at a time"))
            .unwrap_or_default(),
        job.dir.join(MERGE_SCRIPT).display()
    );
    for (label, cmd) in job.commands(&script) {
        println!("{:<9} {cmd}", format!("{label}:"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job() -> Job {
        Job {
            name: "kirchhoff-atlas".into(),
            binary: "/opt/k/bin/kirchhoff".into(),
            spec: "/home/u/my specs/atlas.toml".into(),
            run: "/scratch/u/atlas".into(),
            dir: "/scratch/u/atlas/slurm".into(),
            shards: 64,
            command: "sweep".into(),
            points: 1_000_000,
            items: "points".into(),
            parallelism: Some(8),
            time: Some("02:00:00".into()),
            partition: Some("short".into()),
            cpus: 16,
        }
    }

    #[test]
    fn the_array_script_has_every_directive_and_the_shard_command() {
        let s = job().run_sbatch();
        assert!(s.starts_with("#!/bin/bash\n"));
        for line in [
            "#SBATCH --job-name=kirchhoff-atlas",
            "#SBATCH --array=0-63%8",
            "#SBATCH --cpus-per-task=16",
            "#SBATCH --time=02:00:00",
            "#SBATCH --partition=short",
            "#SBATCH --requeue",
            "#SBATCH --signal=B:USR1@120",
            "#SBATCH --output=/scratch/u/atlas/slurm/shard-%A_%a.log",
        ] {
            assert!(s.lines().any(|l| l == line), "{line} missing:\n{s}");
        }
        assert!(s.contains(
            "exec /opt/k/bin/kirchhoff sweep '/home/u/my specs/atlas.toml' --out \
             /scratch/u/atlas --shards 64 \\\n    --shard \"$SLURM_ARRAY_TASK_ID\" \
             --threads \"${SLURM_CPUS_PER_TASK:-1}\""
        ));
        // every directive precedes the first command (sbatch stops reading there)
        let first_cmd = s.lines().position(|l| l.starts_with("exec")).unwrap();
        let lines: Vec<&str> = s.lines().collect();
        let last_directive = lines
            .iter()
            .rposition(|l| l.starts_with("#SBATCH"))
            .unwrap();
        assert!(last_directive < first_cmd);
    }

    #[test]
    fn the_merge_script_depends_on_nothing_itself_and_merges() {
        let m = job().merge_sbatch();
        assert!(m.contains("#SBATCH --job-name=kirchhoff-atlas-merge\n"));
        assert!(m.contains("#SBATCH --kill-on-invalid-dep=yes\n"));
        assert!(m.contains("#SBATCH --output=/scratch/u/atlas/slurm/merge-%j.log\n"));
        assert!(m.ends_with("exec /opt/k/bin/kirchhoff merge /scratch/u/atlas\n"));
        assert!(!m.contains("--array"));
    }

    #[test]
    fn the_printed_commands_submit_and_resubmit_with_the_throttle() {
        let j = job();
        let c = j.commands(Path::new("/scratch/u/atlas/slurm/run.sbatch"));
        assert_eq!(
            c[0].1,
            "jid=$(sbatch --parsable /scratch/u/atlas/slurm/run.sbatch) && sbatch \
             --dependency=afterok:$jid /scratch/u/atlas/slurm/merge.sbatch"
        );
        assert_eq!(c[1].1, "/opt/k/bin/kirchhoff status /scratch/u/atlas");
        assert!(c[2].1.starts_with(
            "todo=$(/opt/k/bin/kirchhoff status /scratch/u/atlas --array-only) && \
             jid=$(sbatch --parsable --array=\"$todo%8\" /scratch/u/atlas/slurm/run.sbatch)"
        ));
        let one = Job {
            shards: 1,
            parallelism: None,
            ..job()
        };
        assert_eq!(one.array(), "0");
        assert!(!one.commands(Path::new("/r.sbatch"))[2].1.contains('%'));
    }

    #[test]
    fn time_limits_parse_in_every_slurm_form() {
        assert_eq!(parse_time("90"), Some(5400));
        assert_eq!(parse_time("10:30"), Some(630));
        assert_eq!(parse_time("02:00:00"), Some(7200));
        assert_eq!(parse_time("1-12"), Some(129_600));
        assert_eq!(parse_time("1-00:30"), Some(88_200));
        assert_eq!(parse_time("2-03:04:05"), Some(183_845));
        for bad in [
            "", "x", "1:2:3:4", "00:60:00", "00:00:60", "1-24", "-5", "5-", "1h",
        ] {
            assert_eq!(parse_time(bad), None, "{bad}");
        }
        assert_eq!(format_time(7200), "02:00:00");
        assert_eq!(format_time(183_845), "2-03:04:05");
    }

    #[test]
    fn words_are_quoted_for_the_shell_only_when_needed() {
        assert_eq!(sh_quote("/a/b-c_d.toml"), "/a/b-c_d.toml");
        assert_eq!(sh_quote("/a b"), "'/a b'");
        assert_eq!(sh_quote("it's"), r"'it'\''s'");
        assert_eq!(sh_quote("$HOME"), "'$HOME'");
        assert_eq!(sh_quote(""), "''");
    }
}
