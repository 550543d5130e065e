//! What dead runs leave in an output folder: a staging folder marked complete is moved
//! into place (replay), an unmarked one and temporary files are removed.

use super::*;

/// Replays a complete staging folder of a dead run (rename its files into place) or
/// removes an incomplete one, and removes temporary files; the caller holds the lock.
pub(super) fn recover(dir: &Path) -> Result<Vec<String>> {
    let mut notes = vec![];
    let entries = fs::read_dir(dir)
        .map_err(|e| SweepError::io(format!("cannot list '{}'", dir.display()), e))?;
    let mut removed = 0usize;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let s = name.to_string_lossy();
        let path = entry.path();
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if s.starts_with(STAGE_PREFIX) && is_dir {
            if path.join(COMMIT_MARKER).exists() {
                let n = move_into_place(&path, dir, None)?;
                notes.push(format!(
                    "completed the commit of {n} file(s) in '{}' that a killed run had begun",
                    dir.display()
                ));
            }
            if fs::remove_dir_all(&path).is_ok() {
                removed += 1;
            }
        } else if (s.starts_with(TEMP_PREFIX) || s.starts_with(".kirchhoff-probe-"))
            && fs::remove_file(&path).is_ok()
        {
            removed += 1;
        } else if let Some(pid) = legacy_temp_pid(&s)
            && !Path::new(&format!("/proc/{pid}")).exists()
            && fs::remove_file(&path).is_ok()
        {
            removed += 1;
        }
    }
    if removed > 0 {
        notes.push(format!(
            "removed {removed} temporary file(s) or folder(s) that interrupted runs left in '{}'",
            dir.display()
        ));
    }
    Ok(notes)
}

/// The pid in a temporary name of kirchhoff before output sets (`.NAME.tmp-PID`, figures
/// `.NAME.tmp-PID.tmp-PID.EXT`).
pub(super) fn legacy_temp_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let digits = |s: &str| -> Option<u32> {
        (!s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse().ok())
            .flatten()
    };
    // tables: `.NAME.parquet.tmp-PID`
    if let Some((base, pid)) = rest.rsplit_once(".tmp-")
        && base.ends_with(".parquet")
        && let Some(p) = digits(pid)
    {
        return Some(p);
    }
    // figures: `.NAME.EXT.tmp-PID.tmp-PID.EXT` (EXT svg or png)
    for ext in ["svg", "png"] {
        if let Some(inner) = rest.strip_suffix(&format!(".{ext}"))
            && let Some((first, pid2)) = inner.rsplit_once(".tmp-")
            && let Some((base, pid1)) = first.rsplit_once(".tmp-")
            && base.ends_with(&format!(".{ext}"))
            && let (Some(a), Some(_)) = (digits(pid1), digits(pid2))
        {
            return Some(a);
        }
    }
    None
}

/// One rename of a commit, for [`roll_back`]: the destination, where the file renamed
/// there came from, and the hard link that keeps the file it replaced (`None`: there
/// was none; `Some(Err)`: there was one but it could not be kept).
pub(super) struct Moved {
    to: PathBuf,
    from: PathBuf,
    previous: Option<std::result::Result<PathBuf, String>>,
}

/// Prefix, inside a staging folder, of the hard links that keep the files a commit
/// replaces until it has finished.
const PREVIOUS_PREFIX: &str = ".kirchhoff-previous-";

#[cfg(test)]
thread_local! {
    /// Tests: the number of renames that succeed before one fails.
    pub(super) static RENAMES_BEFORE_FAILURE: std::cell::Cell<usize> =
        const { std::cell::Cell::new(usize::MAX) };
}

fn rename(from: &Path, to: &Path) -> std::io::Result<()> {
    #[cfg(test)]
    {
        let left = RENAMES_BEFORE_FAILURE.with(|c| c.get());
        if left == 0 {
            return Err(std::io::Error::other("simulated failure"));
        }
        RENAMES_BEFORE_FAILURE.with(|c| c.set(left.saturating_sub(1)));
    }
    fs::rename(from, to)
}

/// Renames every file of the staging folder `stage` into `dir`: the file its commit
/// marker names (the set's seal) after the others, the manifest last; returns the number
/// of files moved. With a `journal`, each rename is recorded there, and a file it
/// replaces is kept as a hard link in the stage first, so that [`roll_back`] can undo it.
pub(super) fn move_into_place(
    stage: &Path,
    dir: &Path,
    mut journal: Option<&mut Vec<Moved>>,
) -> Result<usize> {
    let seal = read_text(&stage.join(COMMIT_MARKER)).unwrap_or_default();
    let mut names: Vec<OsString> = fs::read_dir(stage)
        .map_err(|e| SweepError::io(format!("cannot list '{}'", stage.display()), e))?
        .flatten()
        .map(|e| e.file_name())
        .filter(|n| {
            let s = n.to_string_lossy();
            !s.starts_with(".kirchhoff")
        })
        .collect();
    // the seal, then the manifest last: each describes files that are then all in place
    names.sort_by_key(|n| {
        let sealed = !seal.is_empty() && n.as_os_str() == std::ffi::OsStr::new(&seal);
        (n == MANIFEST_FILE, sealed)
    });
    for (k, n) in names.iter().enumerate() {
        let to = dir.join(n);
        let from = stage.join(n);
        if let Some(j) = journal.as_deref_mut() {
            let previous = fs::symlink_metadata(&to).ok().map(|_| {
                let keep = stage.join(format!("{PREVIOUS_PREFIX}{k}"));
                fs::hard_link(&to, &keep)
                    .map(|()| keep)
                    .map_err(|e| crate::error::os_message(&e))
            });
            rename(&from, &to).map_err(|e| SweepError::Output {
                path: to.clone(),
                reason: crate::error::os_message(&e),
            })?;
            j.push(Moved { to, from, previous });
        } else {
            rename(&from, &to).map_err(|e| SweepError::Output {
                path: to.clone(),
                reason: crate::error::os_message(&e),
            })?;
        }
    }
    sync_dir(dir)?;
    Ok(names.len())
}

/// Undoes the renames of `journal`, last first: the file each replaced (kept as a hard
/// link) goes back into place, and a new file where there was none goes back into its
/// stage. Returns what could not be undone.
pub(super) fn roll_back(journal: &[Moved]) -> std::result::Result<(), String> {
    let mut failures = vec![];
    for m in journal.iter().rev() {
        let undone = match &m.previous {
            None => fs::rename(&m.to, &m.from).map_err(|e| crate::error::os_message(&e)),
            Some(Ok(keep)) => fs::rename(keep, &m.to).map_err(|e| crate::error::os_message(&e)),
            Some(Err(why)) => Err(format!("the file it replaced could not be kept ({why})")),
        };
        if let Err(why) = undone {
            failures.push(format!("'{}': {why}", m.to.display()));
        }
    }
    for m in journal {
        if let Some(p) = m.from.parent() {
            let _ = sync_dir(p);
        }
        if let Some(p) = m.to.parent() {
            let _ = sync_dir(p);
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(failures.join("; "))
    }
}

pub(super) fn sync_dir(dir: &Path) -> Result<()> {
    // (fsync on a folder makes its entries durable; not supported everywhere)
    if let Ok(f) = File::open(dir) {
        let _ = f.sync_all();
    }
    Ok(())
}
