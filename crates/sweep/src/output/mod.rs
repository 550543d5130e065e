//! Output sets: everything one run writes, committed all-or-nothing.
//!
//! A run declares its outputs before any work ([`OutputPlan::file`],
//! [`OutputPlan::file_in`]); each path is checked then, on the resolved file: an existing
//! symbolic link, fifo, device, socket, folder or read-only file is refused rather than
//! replaced, and two outputs that are the same file (compared by device and inode, so
//! `x.png` and `./x.png` or a hard link are caught) are refused, and so is an output
//! that is an input of the run ([`note_input`]: the spec file, recorded when it is read).
//! Nothing is created by a refusal.
//!
//! [`OutputPlan::open`] then, for each destination folder, takes the folder's run lock
//! (`.kirchhoff.lock`, an advisory `flock` held for the whole run: a second run into the
//! same folder is refused with [`SweepError::Busy`] naming the holder's pid, host, start
//! time and command; a lock left by a killed run is released by the kernel and only
//! reported), clears the debris of runs that died (their staging folders and temporary
//! files), refuses a manifest it could not replace (anything but a writable regular file
//! with one name), and makes a hidden staging folder `.kirchhoff-stage-PID-N` beside the
//! outputs. kirchhoff's own files in an output folder (the lock, the manifest, a shard's
//! files) are opened only if they are regular files ([`open_for_reading`]: `O_NOFOLLOW |
//! O_NONBLOCK`, then the type and link count checked on the open descriptor), so a link
//! never leads a write out of the folder and a fifo never blocks a run.
//! The run writes its files into the staging folder ([`OutputSet::staged`]).
//!
//! [`OutputSet::commit`] makes the staged files durable (`fsync`), checks every
//! destination and manifest again (what appeared there during the run stops the commit
//! before anything moves), updates the folder's manifest `kirchhoff-manifest.json` (which
//! files belong to which run: the run id, command, command line, time, and every file's
//! size), marks the staging folder complete (a `COMMIT` marker naming the set's seal, see
//! [`OutputPlan::seal`]), renames every file into place (the seal, then the manifest
//! last; each replaced file is kept as a hard link in the stage until the end) and
//! removes the staging folder. A rename that fails undoes the ones before it (in every
//! folder of the set), so a failed commit leaves the previous outputs and no stage. A run
//! that fails or is interrupted before the commit leaves the previous outputs untouched
//! and its staging folder is removed; a run killed during the commit (between the marker
//! and the last rename) is completed by the next run into the folder, which replays the
//! marked staging folder before anything else.

use crate::error::{Result, SweepError, usage};
use std::collections::BTreeMap;
use std::ffi::OsString;
use std::fs::{self, File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// The lock file of an output folder.
pub const LOCK_FILE: &str = ".kirchhoff.lock";
/// The manifest of an output folder.
pub const MANIFEST_FILE: &str = "kirchhoff-manifest.json";
/// Prefix of staging folders.
pub const STAGE_PREFIX: &str = ".kirchhoff-stage-";
/// Prefix of temporary files (see [`crate::table::temp_path`]).
pub const TEMP_PREFIX: &str = ".kirchhoff-tmp-";
/// The marker that makes a staging folder complete (to be renamed into place).
const COMMIT_MARKER: &str = ".kirchhoff-commit";

mod lock;
mod manifest;
mod paths;
mod recover;

use lock::DirLock;
use manifest::check_manifest;
pub use manifest::{Manifest, ManifestFile, ManifestRun};
use paths::*;
pub use paths::{open_for_reading, read_text};
use recover::*;

static SEQ: AtomicU64 = AtomicU64::new(0);

/// The staging folders and locks of this process's open sets, for [`abandon_all`]; a
/// commit holds the mutex for its whole sequence, so an abandon never cuts one in half.
static OPEN: Mutex<Vec<Registered>> = Mutex::new(Vec::new());

/// An open folder of a set: its staging folder, its lock file, whether it is committed.
struct Registered {
    stage: PathBuf,
    lock: PathBuf,
    committed: bool,
}

fn open_sets() -> std::sync::MutexGuard<'static, Vec<Registered>> {
    OPEN.lock().unwrap_or_else(|p| p.into_inner())
}

/// The files this process reads as inputs (see [`note_input`]).
static INPUTS: Mutex<Vec<Input>> = Mutex::new(Vec::new());

/// A file read as an input: its (device, inode), its path and what it is, for messages.
struct Input {
    id: (u64, u64),
    path: PathBuf,
    what: String,
}

/// Records that this process reads the file `path` as an input (`what` says which, for
/// messages: "the spec"). An output that is the same file, by device and inode (so
/// `x`, `./x`, `sub/../x`, a hard link and the target of a symbolic link compare
/// equal), is refused when it is declared or, for inputs read later, when the plan is
/// opened: before any work, and before the input could be replaced.
pub fn note_input(path: &Path, what: &str) {
    if let Ok(m) = fs::metadata(path) {
        INPUTS
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(Input {
                id: dev_ino(&m),
                path: path.to_path_buf(),
                what: what.to_string(),
            });
    }
}

/// Refuses the output `path` (named by `arg`) if it is a file this process reads.
fn check_not_input(path: &Path, arg: &str) -> Result<()> {
    let Ok(m) = fs::symlink_metadata(path) else {
        return Ok(());
    };
    let id = dev_ino(&m);
    let inputs = INPUTS.lock().unwrap_or_else(|p| p.into_inner());
    // (the input's path must still be that file: an inode freed and reused since is not it)
    let same = |i: &&Input| i.id == id && fs::metadata(&i.path).is_ok_and(|m| dev_ino(&m) == id);
    match inputs.iter().find(same) {
        Some(i) => Err(usage(format!(
            "{arg}: the output '{}' is {} this run reads ('{}'): writing it would replace \
             the input; choose another output path or folder",
            path.display(),
            i.what,
            i.path.display()
        ))),
        None => Ok(()),
    }
}

/// What [`abandon_all`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Abandoned {
    /// Output folders whose staged files were removed (nothing written there).
    pub removed: usize,
    /// Output folders whose set had already been committed.
    pub committed: usize,
}

/// Removes the staging folders and lock files of every set this process has open (after
/// any commit in progress has finished), for a process about to exit at once (a signal
/// during work that cannot stop between batches). The sets themselves are not usable
/// afterwards; the caller exits.
pub fn abandon_all() -> Abandoned {
    let mut open = open_sets();
    let mut found = Abandoned::default();
    for r in open.drain(..) {
        if r.committed {
            found.committed += 1;
        } else {
            let _ = fs::remove_dir_all(&r.stage);
            found.removed += 1;
        }
        let _ = fs::remove_file(&r.lock);
    }
    // (kept locked: no set may start committing before the process exits)
    std::mem::forget(open);
    found
}

/// One declared output file.
#[derive(Clone, Debug)]
struct Target {
    /// The path as given (for messages).
    path: PathBuf,
    /// Its folder as given (`.` for a bare name).
    dir: PathBuf,
    /// Its file name.
    name: OsString,
    /// The argument or spec key that named it (for messages).
    arg: String,
    /// Whether it is the file renamed last (see [`OutputPlan::seal`]).
    seal: bool,
    /// Whether the folder may be created by [`OutputPlan::open`].
    create_dir: bool,
    /// The identity of the file: (device, inode) of its folder and its name.
    key: FileKey,
    /// (device, inode) of the file itself when it exists (hard links).
    inode: Option<(u64, u64)>,
}

/// The outputs a run will write, checked before any work. See the module docs.
#[derive(Debug)]
pub struct OutputPlan {
    command: String,
    targets: Vec<Target>,
    manifest: bool,
}

impl OutputPlan {
    /// An empty plan for a run of `command` (recorded in the lock and the manifest).
    pub fn new(command: &str) -> Self {
        Self {
            command: command.to_string(),
            targets: vec![],
            manifest: true,
        }
    }

    /// Commits without the folder manifest (a folder whose files describe themselves,
    /// such as a shard's, whose `_shard.json` is its manifest: see [`crate::shard`]).
    pub fn without_manifest(mut self) -> Self {
        self.manifest = false;
        self
    }

    /// Makes the declared file `handle` the one that seals the set: at the commit it is
    /// renamed after every other file of every folder (its folder is committed last), also
    /// when the next run completes the commit of a killed one. A reader that finds it
    /// therefore finds every other file of the set in place (a shard's `_shard.json`).
    pub fn seal(&mut self, handle: usize) {
        for (i, t) in self.targets.iter_mut().enumerate() {
            t.seal = i == handle;
        }
    }

    /// Declares the output file `path`, named by the argument `arg` in messages; its
    /// folder must exist. Returns the handle for [`OutputSet::staged`].
    pub fn file(&mut self, path: &Path, arg: &str) -> Result<usize> {
        self.declare(path, arg, false)
    }

    /// Declares the file `name` inside the output folder `dir` (named by `arg`), which
    /// [`OutputPlan::open`] creates if it is missing.
    pub fn file_in(&mut self, dir: &Path, name: &str, arg: &str) -> Result<usize> {
        if dir.exists() && !dir.is_dir() {
            return Err(usage(format!(
                "{arg}: '{}' is a file, not a folder",
                dir.display()
            )));
        }
        self.declare(&dir.join(name), arg, true)
    }

    fn declare(&mut self, path: &Path, arg: &str, create_dir: bool) -> Result<usize> {
        let shown = path.display();
        let trailing_slash = path.as_os_str().as_encoded_bytes().last() == Some(&b'/');
        let name = match path.file_name() {
            Some(n) if !trailing_slash => n.to_os_string(),
            _ => return Err(usage(format!("{arg}: '{shown}' is not a file path"))),
        };
        let reserved = {
            let n = name.to_string_lossy();
            n.starts_with(".kirchhoff") || (self.manifest && n == MANIFEST_FILE)
        };
        if reserved {
            return Err(usage(format!(
                "{arg}: '{shown}' is a name kirchhoff keeps for itself (its lock, staging, \
                 manifest): choose another name"
            )));
        }
        let dir = folder_of(path);
        match fs::metadata(&dir) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => {
                return Err(usage(format!(
                    "{arg}: '{}' is a file, not a folder",
                    dir.display()
                )));
            }
            Err(_) if create_dir => {}
            Err(_) => {
                return Err(usage(format!(
                    "{arg}: folder '{}' does not exist",
                    dir.display()
                )));
            }
        }
        let mut inode = None;
        match fs::symlink_metadata(path) {
            Ok(m) if m.file_type().is_file() => {
                if read_only(&m) {
                    return Err(usage(format!(
                        "{arg}: '{shown}' is read-only: make it writable or choose another path"
                    )));
                }
                inode = Some(dev_ino(&m));
                check_not_input(path, arg)?;
            }
            Ok(m) if m.is_dir() => {
                return Err(usage(format!(
                    "{arg}: '{shown}' is a folder, not a file path"
                )));
            }
            Ok(m) => {
                return Err(usage(format!(
                    "{arg}: '{shown}' is a {}: kirchhoff replaces only regular files; \
                     choose another path",
                    kind_of(&m)
                )));
            }
            Err(_) => {}
        }
        let key = folder_key(&dir).map_err(|e| {
            usage(format!(
                "{arg}: cannot resolve '{shown}': {}",
                crate::error::os_message(&e)
            ))
        })?;
        let key = FileKey {
            folder: key,
            name: name.clone(),
        };
        for t in &self.targets {
            if t.key == key || (inode.is_some() && t.inode == inode) {
                return Err(usage(format!(
                    "{arg}: '{shown}' is the same file as the {} output '{}': give two \
                     different files",
                    t.arg,
                    t.path.display()
                )));
            }
        }
        self.targets.push(Target {
            path: path.to_path_buf(),
            dir,
            name,
            arg: arg.to_string(),
            seal: false,
            create_dir,
            key,
            inode,
        });
        Ok(self.targets.len() - 1)
    }

    /// Creates missing output folders, takes each folder's lock, replays or removes what
    /// dead runs left, and makes the staging folders. On any failure, everything made
    /// here is removed again.
    pub fn open(self) -> Result<OutputSet> {
        // inputs read after the declaration (nothing is created yet)
        for t in &self.targets {
            check_not_input(&t.path, &t.arg)?;
        }
        let run_id = format!(
            "{}-{}-{}",
            crate::provenance::now_rfc3339(),
            std::process::id(),
            SEQ.fetch_add(1, Ordering::Relaxed)
        );
        let mut set = OutputSet {
            manifest: self.manifest,
            command: self.command.clone(),
            run_id,
            dirs: vec![],
            targets: vec![],
            notes: vec![],
        };
        for t in &self.targets {
            // the same folder, also when the keys were taken on either side of its
            // creation by another run (a shard of a job array making the table's folder
            // while this one declares its files): an opened folder exists, so its identity
            // is its own inode
            let di = match set
                .dirs
                .iter()
                .position(|d| d.key == t.key.folder || same_folder(&d.dir, &t.dir))
            {
                Some(i) => i,
                None => {
                    let d = FolderStage::open(
                        &t.dir,
                        t.key.folder.clone(),
                        t.create_dir,
                        &t.arg,
                        &self.command,
                        self.manifest,
                    )?;
                    set.notes.extend(d.notes.iter().cloned());
                    set.dirs.push(d);
                    set.dirs.len() - 1
                }
            };
            if let Some(other) = set
                .targets
                .iter()
                .zip(&self.targets)
                .find(|(s, _)| s.dir == di && s.name == t.name)
                .map(|(_, o)| o)
            {
                return Err(usage(format!(
                    "{}: '{}' is the same file as the {} output '{}': give two different files",
                    t.arg,
                    t.path.display(),
                    other.arg,
                    other.path.display()
                )));
            }
            let staged = set.dirs[di].stage.join(&t.name);
            set.targets.push(Staged {
                path: t.path.clone(),
                staged,
                name: t.name.clone(),
                dir: di,
                seal: t.seal,
            });
        }
        Ok(set)
    }
}

/// Whether the existing folders `a` and `b` are one (by device and inode).
fn same_folder(a: &Path, b: &Path) -> bool {
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => dev_ino(&x) == dev_ino(&y),
        _ => false,
    }
}

/// A file of an open set: where it goes and where it is written first.
#[derive(Debug)]
struct Staged {
    path: PathBuf,
    staged: PathBuf,
    name: OsString,
    dir: usize,
    seal: bool,
}

/// An output folder taken by this run: its lock and staging folder.
#[derive(Debug)]
struct FolderStage {
    /// Set once the stage is marked complete: from then on it is never removed here but
    /// moved into place, now or by the next run (replay).
    keep: bool,
    key: FolderKey,
    dir: PathBuf,
    /// The argument that named the folder (for messages).
    arg: String,
    stage: PathBuf,
    /// The topmost folder this run created (removed again if nothing is committed).
    created: Option<PathBuf>,
    lock: Option<DirLock>,
    notes: Vec<String>,
}

impl FolderStage {
    fn open(
        dir: &Path,
        key: FolderKey,
        create: bool,
        arg: &str,
        command: &str,
        manifest: bool,
    ) -> Result<Self> {
        let mut created = None;
        if create && !dir.exists() {
            // the topmost missing ancestor, removed again on failure
            let mut top = dir.to_path_buf();
            while let Some(p) = top.parent() {
                if p.as_os_str().is_empty() || p.exists() {
                    break;
                }
                top = p.to_path_buf();
            }
            if let Err(e) = fs::create_dir_all(dir) {
                // the levels made before the one that failed go again
                remove_empty_up_to(dir, &top);
                return Err(usage(format!(
                    "{arg}: cannot create folder '{}': {}",
                    dir.display(),
                    crate::error::os_message(&e)
                )));
            }
            created = Some(top);
        }
        let mut me = FolderStage {
            keep: false,
            key,
            dir: dir.to_path_buf(),
            arg: arg.to_string(),
            stage: PathBuf::new(),
            created,
            lock: None,
            notes: vec![],
        };
        let lock = DirLock::acquire(dir, arg, command)?;
        if let Some(stale) = &lock.stale {
            me.notes.push(format!(
                "a lock left in '{}' by a run that ended without releasing it ({stale}) was cleared",
                dir.display()
            ));
        }
        me.lock = Some(lock);
        me.notes.extend(recover(dir)?);
        // a manifest that could not be replaced is refused before any work
        if manifest {
            check_manifest(dir, arg)?;
        }
        let stage = dir.join(format!(
            "{STAGE_PREFIX}{}-{}",
            std::process::id(),
            SEQ.fetch_add(1, Ordering::Relaxed)
        ));
        fs::create_dir(&stage).map_err(|e| {
            usage(format!(
                "{arg}: folder '{}' is not writable ({})",
                dir.display(),
                crate::error::os_message(&e)
            ))
        })?;
        open_sets().push(Registered {
            stage: stage.clone(),
            lock: dir.join(LOCK_FILE),
            committed: false,
        });
        me.stage = stage;
        Ok(me)
    }
}

impl Drop for FolderStage {
    fn drop(&mut self) {
        open_sets().retain(|r| r.stage != self.stage);
        if !self.stage.as_os_str().is_empty() && !self.keep {
            let _ = fs::remove_dir_all(&self.stage);
        }
        // the lock goes before a folder this run created (it lives inside)
        self.lock.take();
        if let Some(top) = &self.created {
            remove_empty_up_to(&self.dir, top);
        }
    }
}

/// Removes `dir` and its parents up to `top` while they are empty (and exist): nothing
/// else may be lost.
fn remove_empty_up_to(dir: &Path, top: &Path) {
    let mut cur = dir.to_path_buf();
    loop {
        let gone = fs::remove_dir(&cur).is_ok() || !cur.exists();
        if !gone || cur == top {
            break;
        }
        match cur.parent() {
            Some(p) if !p.as_os_str().is_empty() => cur = p.to_path_buf(),
            _ => break,
        }
    }
}

/// The open outputs of a run: staging folders under lock. Dropped without
/// [`OutputSet::commit`], it removes everything staged and leaves the folders as they were.
#[derive(Debug)]
pub struct OutputSet {
    manifest: bool,
    command: String,
    run_id: String,
    dirs: Vec<FolderStage>,
    targets: Vec<Staged>,
    notes: Vec<String>,
}

impl OutputSet {
    /// Where to write the declared file `handle` (inside the staging folder).
    pub fn staged(&self, handle: usize) -> &Path {
        &self.targets[handle].staged
    }

    /// The final path of the declared file `handle`.
    pub fn final_path(&self, handle: usize) -> &Path {
        &self.targets[handle].path
    }

    /// The run id (also recorded in the manifest; add it to tables' metadata with
    /// [`OutputSet::metadata`]).
    pub fn run_id(&self) -> &str {
        &self.run_id
    }

    /// The `run_id` metadata entry for tables of this set.
    pub fn metadata(&self) -> (String, String) {
        ("run_id".to_string(), self.run_id.clone())
    }

    /// What opening found and fixed (stale locks cleared, debris removed, commits of
    /// killed runs completed), one sentence each, for the caller to report.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Turns a failure to write the file `handle` into [`SweepError::Output`] naming its
    /// final path and the operating system's reason, if an I/O error caused it (other
    /// errors are returned unchanged).
    pub fn write_error(&self, handle: usize, e: SweepError) -> SweepError {
        match io_cause(&e) {
            Some(reason) => SweepError::Output {
                path: self.targets[handle].path.clone(),
                reason,
            },
            None => e,
        }
    }

    /// Writes `table` as the Parquet file `handle` with the key-value metadata `meta`;
    /// errors name its final path. Returns the number of rows.
    #[cfg(feature = "parquet")]
    pub fn write_table(
        &self,
        handle: usize,
        table: &crate::table::Table,
        meta: &[(String, String)],
    ) -> Result<usize> {
        crate::table::write_parquet(self.staged(handle), table, meta)
            .map_err(|e| self.write_error(handle, e))
    }

    /// Writes `bytes` as the file `handle` (a figure); errors name its final path.
    pub fn write_file(&self, handle: usize, bytes: &[u8]) -> Result<()> {
        let t = &self.targets[handle];
        let fail = |e: std::io::Error| SweepError::Output {
            path: t.path.clone(),
            reason: crate::error::os_message(&e),
        };
        let mut f = File::create(&t.staged).map_err(fail)?;
        f.write_all(bytes).map_err(fail)?;
        f.sync_all().map_err(fail)
    }

    /// Commits every declared file: all of them must have been written. See the module
    /// docs for the sequence. All-or-nothing: a destination or manifest that cannot be
    /// replaced is found before anything moves, and a rename that fails anyway undoes
    /// the renames before it (the previous files are restored from hard links kept in
    /// the staging folder); either way the previous outputs stay and no stage is left.
    pub fn commit(mut self) -> Result<()> {
        let manifest = self.manifest;
        let mut registry = open_sets();
        for t in &self.targets {
            let f = File::open(&t.staged).map_err(|e| {
                SweepError::Internal(format!(
                    "the output '{}' was not written ({})",
                    t.path.display(),
                    crate::error::os_message(&e)
                ))
            })?;
            f.sync_all().map_err(|e| SweepError::Output {
                path: t.path.clone(),
                reason: crate::error::os_message(&e),
            })?;
        }
        // nothing moves unless everything can: what appeared at a destination during the
        // run (a folder, a link, a fifo) or a manifest that cannot be replaced stops the
        // commit here, before the first rename
        for t in &self.targets {
            if let Some(kind) = unsafe_entry(&t.path, false) {
                return Err(SweepError::Output {
                    path: t.path.clone(),
                    reason: format!(
                        "a {kind} is there now, which kirchhoff does not replace; nothing of \
                         this run was written"
                    ),
                });
            }
        }
        if manifest {
            for d in &self.dirs {
                check_manifest(&d.dir, &d.arg)?;
            }
        }
        let committed = crate::provenance::now_rfc3339();
        let command_line = crate::provenance::command_line();
        for (di, d) in self.dirs.iter().enumerate() {
            if !manifest {
                break;
            }
            let mut m = Manifest::read(&d.dir);
            m.version = 1;
            let mut files = vec![];
            for t in self.targets.iter().filter(|t| t.dir == di) {
                let name = t.name.to_string_lossy().into_owned();
                let bytes = fs::metadata(&t.staged).map(|m| m.len()).unwrap_or(0);
                m.files.insert(
                    name.clone(),
                    ManifestFile {
                        run: self.run_id.clone(),
                        bytes,
                    },
                );
                files.push(name);
            }
            m.runs.insert(
                self.run_id.clone(),
                ManifestRun {
                    command: self.command.clone(),
                    command_line: command_line.clone(),
                    committed: committed.clone(),
                    tool_version: format!(
                        "{} ({})",
                        crate::provenance::VERSION,
                        crate::provenance::GIT_COMMIT
                    ),
                    files,
                },
            );
            // runs whose files have all been replaced are forgotten
            let owners: std::collections::BTreeSet<&String> =
                m.files.values().map(|f| &f.run).collect();
            m.runs.retain(|id, _| owners.contains(id));
            let owned = &m.files;
            for (id, r) in m.runs.iter_mut() {
                r.files
                    .retain(|f| owned.get(f).is_some_and(|e| &e.run == id));
            }
            let text = serde_json::to_string_pretty(&m)
                .map_err(|e| SweepError::Internal(format!("manifest: {e}")))?;
            write_synced(&d.stage.join(MANIFEST_FILE), text.as_bytes(), &d.dir)?;
        }
        // the folders in order, the one of the sealing file last
        let seal_dir = self.targets.iter().find(|t| t.seal).map(|t| t.dir);
        let mut order: Vec<usize> = (0..self.dirs.len()).collect();
        order.sort_by_key(|&i| Some(i) == seal_dir);
        // every folder's staging is complete before anything moves (`self`, a parameter,
        // is dropped after `registry`: its Drop takes the registry's mutex again); the
        // marker names the sealing file, renamed last also by a replay
        for (di, d) in self.dirs.iter_mut().enumerate() {
            let seal = self
                .targets
                .iter()
                .find(|t| t.seal && t.dir == di)
                .map(|t| t.name.to_string_lossy().into_owned())
                .unwrap_or_default();
            write_synced(&d.stage.join(COMMIT_MARKER), seal.as_bytes(), &d.dir)?;
            sync_dir(&d.stage)?;
            d.keep = true;
        }
        let mut journal = vec![];
        let mut failed = None;
        for &di in &order {
            let d = &self.dirs[di];
            if let Err(e) = move_into_place(&d.stage, &d.dir, Some(&mut journal)) {
                failed = Some((di, e));
                break;
            }
        }
        if let Some((di, e)) = failed {
            let stage = self.dirs[di].stage.clone();
            return match roll_back(&journal) {
                Ok(()) => {
                    // as before the commit: the stages go (Drop), the previous files stay
                    for d in &mut self.dirs {
                        let _ = fs::remove_file(d.stage.join(COMMIT_MARKER));
                        d.keep = false;
                    }
                    Err(SweepError::Output {
                        path: self.dirs[di].dir.clone(),
                        reason: format!(
                            "{e}; the files renamed before it were restored: nothing of this \
                             run was written"
                        ),
                    })
                }
                Err(why) => Err(SweepError::Output {
                    path: self.dirs[di].dir.clone(),
                    reason: format!(
                        "{e}, and undoing the renames before it failed ({why}); the rest of \
                         this run's outputs are kept in '{}' and the next run into the folder \
                         completes the commit",
                        stage.display()
                    ),
                }),
            };
        }
        for d in &mut self.dirs {
            // moved: the (empty) stage and its backups may go
            d.keep = false;
            for r in registry.iter_mut().filter(|r| r.stage == d.stage) {
                r.committed = true;
            }
        }
        drop(registry);
        Ok(())
    }
}

/// The message of the first I/O error in `e`'s chain of sources.
pub fn io_cause(e: &(dyn std::error::Error + 'static)) -> Option<String> {
    let mut cur = Some(e);
    while let Some(c) = cur {
        if let Some(io) = c.downcast_ref::<std::io::Error>() {
            return Some(crate::error::os_message(io));
        }
        cur = c.source();
    }
    None
}

fn write_synced(path: &Path, bytes: &[u8], dir: &Path) -> Result<()> {
    let fail = |e: std::io::Error| SweepError::Output {
        path: dir.join(path.file_name().unwrap_or_default()),
        reason: crate::error::os_message(&e),
    };
    let mut f = File::create(path).map_err(fail)?;
    f.write_all(bytes).and_then(|()| f.sync_all()).map_err(fail)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "kirchhoff-output-{tag}-{}-{}",
            std::process::id(),
            SEQ.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_set_dropped_without_commit_leaves_nothing() {
        let d = temp("drop");
        let mut plan = OutputPlan::new("test");
        let a = plan
            .file_in(&d.join("new/deeper"), "a.txt", "--out")
            .unwrap();
        let set = plan.open().unwrap();
        set.write_file(a, b"x").unwrap();
        assert!(d.join("new/deeper").is_dir());
        drop(set);
        assert_eq!(
            names(&d),
            Vec::<String>::new(),
            "created folders removed again"
        );
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_commit_moves_every_file_and_writes_the_manifest() {
        let d = temp("commit");
        fs::write(d.join("a.txt"), b"old").unwrap();
        let mut plan = OutputPlan::new("test");
        let a = plan.file(&d.join("a.txt"), "--out").unwrap();
        let b = plan.file(&d.join("b.txt"), "--plot").unwrap();
        let set = plan.open().unwrap();
        set.write_file(a, b"new a").unwrap();
        set.write_file(b, b"new b").unwrap();
        // before the commit, the old file is in place
        assert_eq!(fs::read(d.join("a.txt")).unwrap(), b"old");
        let id = set.run_id().to_string();
        set.commit().unwrap();
        assert_eq!(names(&d), ["a.txt", "b.txt", MANIFEST_FILE]);
        assert_eq!(fs::read(d.join("a.txt")).unwrap(), b"new a");
        let m = Manifest::read(&d);
        assert_eq!(m.files["b.txt"].run, id);
        assert_eq!(m.files["b.txt"].bytes, 5);
        assert_eq!(m.runs[&id].files, ["a.txt", "b.txt"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_missing_output_is_an_internal_error_at_commit() {
        let d = temp("missing");
        let mut plan = OutputPlan::new("test");
        plan.file(&d.join("a.txt"), "--out").unwrap();
        let set = plan.open().unwrap();
        assert!(matches!(set.commit(), Err(SweepError::Internal(_))));
        assert_eq!(names(&d), Vec::<String>::new());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_folder_created_by_another_run_between_two_declarations_is_one_folder() {
        // two shards of a job array start together: one declares its files in
        // `run/table/shard=0000` while the other creates `run/table` for its own shard.
        // The folder's key changes between the declarations (nearest existing ancestor
        // `run`, then `run/table`); opened, it is still one folder with one lock (before,
        // the second lock on it found the first and the shard called itself busy).
        let d = temp("race");
        let shard = d.join("table").join("shard=0000");
        let mut plan = OutputPlan::new("test");
        let a = plan.file_in(&shard, "part-0.parquet", "--out").unwrap();
        fs::create_dir(d.join("table")).unwrap();
        let b = plan.file_in(&shard, "_shard.json", "--out").unwrap();
        let set = plan.open().unwrap();
        set.write_file(a, b"part").unwrap();
        set.write_file(b, b"seal").unwrap();
        set.commit().unwrap();
        assert_eq!(fs::read(shard.join("part-0.parquet")).unwrap(), b"part");
        assert_eq!(fs::read(shard.join("_shard.json")).unwrap(), b"seal");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn one_file_declared_on_either_side_of_its_folders_creation_is_refused() {
        let d = temp("race-same");
        let shard = d.join("table").join("shard=0000");
        let mut plan = OutputPlan::new("test");
        plan.file_in(&shard, "a.txt", "--out").unwrap();
        fs::create_dir(d.join("table")).unwrap();
        plan.file_in(&shard, "a.txt", "--also").unwrap();
        match plan.open() {
            Err(SweepError::Usage(m)) => assert!(m.contains("the same file"), "{m}"),
            other => panic!("expected a usage error, got {other:?}"),
        }
        // nothing made by the refused set stays (the folder it created is removed again)
        assert_eq!(names(&d.join("table")), Vec::<String>::new());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_held_lock_refuses_a_second_set_naming_the_holder() {
        let d = temp("lock");
        let mut p1 = OutputPlan::new("first");
        p1.file(&d.join("a.txt"), "--out").unwrap();
        let held = p1.open().unwrap();
        let mut p2 = OutputPlan::new("second");
        p2.file(&d.join("b.txt"), "--out").unwrap();
        match p2.open() {
            Err(SweepError::Busy { holder, .. }) => {
                assert!(
                    holder.contains(&format!("pid {}", std::process::id())),
                    "{holder}"
                );
                assert!(holder.contains("`kirchhoff first`"), "{holder}");
            }
            other => panic!("expected Busy, got {other:?}"),
        }
        drop(held);
        let mut p3 = OutputPlan::new("third");
        p3.file(&d.join("b.txt"), "--out").unwrap();
        let s = p3.open().unwrap();
        assert!(s.notes().is_empty(), "{:?}", s.notes());
        drop(s);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_commit_begun_by_a_killed_run_is_completed_by_the_next() {
        // what a run killed between its COMMIT marker and its last rename leaves
        let d = temp("replay");
        fs::write(d.join("a.txt"), b"old a").unwrap();
        let stage = d.join(format!("{STAGE_PREFIX}999999-0"));
        fs::create_dir(&stage).unwrap();
        fs::write(stage.join("b.txt"), b"new b").unwrap();
        fs::write(stage.join(MANIFEST_FILE), b"{}").unwrap();
        fs::write(stage.join(COMMIT_MARKER), b"").unwrap();
        fs::write(d.join("b.txt.unrelated"), b"kept").unwrap();
        // an unfinished stage and a temporary file are removed instead
        let unfinished = d.join(format!("{STAGE_PREFIX}999998-0"));
        fs::create_dir(&unfinished).unwrap();
        fs::write(unfinished.join("a.txt"), b"half").unwrap();
        fs::write(d.join(format!("{TEMP_PREFIX}999998-0")), b"half").unwrap();
        let mut plan = OutputPlan::new("test");
        plan.file(&d.join("c.txt"), "--out").unwrap();
        let set = plan.open().unwrap();
        assert_eq!(set.notes().len(), 2, "{:?}", set.notes());
        drop(set);
        assert_eq!(
            names(&d),
            ["a.txt", "b.txt", "b.txt.unrelated", MANIFEST_FILE]
        );
        assert_eq!(fs::read(d.join("a.txt")).unwrap(), b"old a");
        assert_eq!(fs::read(d.join("b.txt")).unwrap(), b"new b");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn names_kirchhoff_keeps_are_refused() {
        let d = temp("reserved");
        for name in [
            MANIFEST_FILE,
            LOCK_FILE,
            ".kirchhoff-commit",
            ".kirchhoff-tmp-1-2",
        ] {
            let mut plan = OutputPlan::new("test");
            let e = plan.file(&d.join(name), "--out").unwrap_err().to_string();
            assert!(e.contains("keeps for itself"), "{name}: {e}");
        }
        // without a folder manifest, its name is an ordinary one
        let mut plan = OutputPlan::new("test").without_manifest();
        plan.file(&d.join(MANIFEST_FILE), "--out").unwrap();
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_commit_that_fails_half_way_is_kept_and_completed_by_the_next_run() {
        // (issue 27, item 2: this test asserted that a folder appearing at a destination
        // during the run left half the outputs renamed and a marked stage for the next
        // run; the commit now finds it before the first rename and moves nothing)
        let d = temp("halfway");
        fs::write(d.join("a.txt"), b"old a").unwrap();
        let mut plan = OutputPlan::new("test");
        let a = plan.file(&d.join("a.txt"), "--out").unwrap();
        let b = plan.file(&d.join("b.txt"), "--plot").unwrap();
        let set = plan.open().unwrap();
        set.write_file(a, b"new a").unwrap();
        set.write_file(b, b"new b").unwrap();
        // something appears at b.txt meanwhile that a rename cannot replace
        fs::create_dir(d.join("b.txt")).unwrap();
        fs::write(d.join("b.txt/x"), b"x").unwrap();
        let e = set.commit().unwrap_err().to_string();
        assert!(
            e.contains("b.txt") && e.contains("a folder is there now"),
            "{e}"
        );
        assert_eq!(names(&d), ["a.txt", "b.txt"], "no stage, no manifest");
        assert_eq!(fs::read(d.join("a.txt")).unwrap(), b"old a");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn fault_a_rename_that_fails_half_way_is_undone() {
        // two folders, an old file in each; the third of five renames fails
        let d = temp("rollback");
        fs::create_dir(d.join("x")).unwrap();
        fs::write(d.join("a.txt"), b"old a").unwrap();
        fs::write(d.join("x/c.txt"), b"old c").unwrap();
        let mut plan = OutputPlan::new("first");
        let a0 = plan.file(&d.join("a.txt"), "--out").unwrap();
        plan.file(&d.join("x/c.txt"), "--plot").unwrap();
        let set = plan.open().unwrap();
        set.write_file(a0, b"first a").unwrap();
        set.write_file(1, b"first c").unwrap();
        set.commit().unwrap();
        let before_top = fs::read(d.join(MANIFEST_FILE)).unwrap();
        let before_x = fs::read(d.join("x").join(MANIFEST_FILE)).unwrap();
        for fail_at in 0..5 {
            let mut plan = OutputPlan::new("second");
            let a = plan.file(&d.join("a.txt"), "--out").unwrap();
            let b = plan.file(&d.join("b.txt"), "--out").unwrap();
            let c = plan.file(&d.join("x/c.txt"), "--plot").unwrap();
            let set = plan.open().unwrap();
            set.write_file(a, b"new a").unwrap();
            set.write_file(b, b"new b").unwrap();
            set.write_file(c, b"new c").unwrap();
            RENAMES_BEFORE_FAILURE.with(|r| r.set(fail_at));
            let e = set.commit().unwrap_err().to_string();
            RENAMES_BEFORE_FAILURE.with(|r| r.set(usize::MAX));
            assert!(e.contains("were restored"), "{fail_at}: {e}");
            assert_eq!(names(&d), ["a.txt", MANIFEST_FILE, "x"], "{fail_at}");
            assert_eq!(names(&d.join("x")), ["c.txt", MANIFEST_FILE], "{fail_at}");
            assert_eq!(fs::read(d.join("a.txt")).unwrap(), b"first a");
            assert_eq!(fs::read(d.join("x/c.txt")).unwrap(), b"first c");
            assert_eq!(fs::read(d.join(MANIFEST_FILE)).unwrap(), before_top);
            assert_eq!(fs::read(d.join("x").join(MANIFEST_FILE)).unwrap(), before_x);
        }
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn invariant_the_seal_is_renamed_last_also_by_a_replay() {
        let d = temp("seal");
        let mut plan = OutputPlan::new("test").without_manifest();
        let hs: Vec<usize> = ["a", "_seal", "b", "c"]
            .iter()
            .map(|n| plan.file(&d.join(n), "--out").unwrap())
            .collect();
        plan.seal(hs[1]);
        let set = plan.open().unwrap();
        for &h in &hs {
            set.write_file(h, b"x").unwrap();
        }
        // the commit stops after 3 renames: the seal is not among them
        RENAMES_BEFORE_FAILURE.with(|r| r.set(3));
        let _ = set.commit().unwrap_err();
        RENAMES_BEFORE_FAILURE.with(|r| r.set(usize::MAX));
        assert_eq!(names(&d), Vec::<String>::new(), "undone");
        // a replay of a marked stage naming its seal
        let stage = d.join(format!("{STAGE_PREFIX}999997-0"));
        fs::create_dir(&stage).unwrap();
        for n in ["a", "_seal", "b", "c"] {
            fs::write(stage.join(n), n).unwrap();
        }
        fs::write(stage.join(COMMIT_MARKER), b"_seal").unwrap();
        RENAMES_BEFORE_FAILURE.with(|r| r.set(3));
        assert!(move_into_place(&stage, &d, None).is_err());
        RENAMES_BEFORE_FAILURE.with(|r| r.set(usize::MAX));
        assert_eq!(
            names(&d),
            [stage.file_name().unwrap().to_str().unwrap(), "a", "b", "c"]
        );
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn fault_an_output_that_is_an_input_is_refused_before_anything_is_made() {
        let d = temp("input");
        fs::write(d.join("stability.parquet"), b"name = 'x'").unwrap();
        note_input(&d.join("stability.parquet"), "the spec file");
        let mut plan = OutputPlan::new("test");
        let e = plan
            .file_in(&d.join("."), "stability.parquet", "--out")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--out: ") && e.contains("the spec file"),
            "{e}"
        );
        // an output declared before the input is read (here through a hard link of
        // it): refused when the plan is opened, before anything is made
        fs::write(d.join("other.toml"), b"").unwrap();
        fs::hard_link(d.join("other.toml"), d.join("alias.toml")).unwrap();
        let mut plan = OutputPlan::new("test");
        plan.file(&d.join("result.parquet"), "--out").unwrap();
        plan.file(&d.join("other.toml"), "--plot").unwrap();
        note_input(&d.join("alias.toml"), "the spec file");
        let e = plan.open().unwrap_err().to_string();
        assert!(e.starts_with("--plot: ") && e.contains("alias.toml"), "{e}");
        assert_eq!(names(&d), ["alias.toml", "other.toml", "stability.parquet"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn legacy_temporaries_are_recognised() {
        assert_eq!(legacy_temp_pid(".stability.parquet.tmp-4242"), Some(4242));
        assert_eq!(legacy_temp_pid(".zones.svg.tmp-77.tmp-77.svg"), Some(77));
        assert_eq!(legacy_temp_pid("stability.parquet.tmp-4242"), None);
        assert_eq!(legacy_temp_pid(".notes.tmp-x"), None);
        // another tool's temporaries are not ours
        assert_eq!(legacy_temp_pid(".cfg.tmp-8812345"), None);
        assert_eq!(legacy_temp_pid(".stability.parquet.tmp-12x"), None);
        assert_eq!(legacy_temp_pid(".a.png.tmp-1.tmp-2.svg"), None);
    }

    #[test]
    fn os_messages_lose_the_error_number() {
        let e = std::io::Error::from_raw_os_error(28);
        assert_eq!(crate::error::os_message(&e), "No space left on device");
    }
}
