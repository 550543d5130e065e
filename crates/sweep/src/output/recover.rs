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
                let n = move_into_place(&path, dir)?;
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

/// Renames every file of the staging folder `stage` into `dir`, the manifest last;
/// returns the number of files moved.
pub(super) fn move_into_place(stage: &Path, dir: &Path) -> Result<usize> {
    let mut names: Vec<OsString> = fs::read_dir(stage)
        .map_err(|e| SweepError::io(format!("cannot list '{}'", stage.display()), e))?
        .flatten()
        .map(|e| e.file_name())
        .filter(|n| {
            let s = n.to_string_lossy();
            !s.starts_with(".kirchhoff")
        })
        .collect();
    // the manifest last: it describes files that are then all in place
    names.sort_by_key(|n| n == MANIFEST_FILE);
    for n in &names {
        let to = dir.join(n);
        fs::rename(stage.join(n), &to).map_err(|e| SweepError::Output {
            path: to.clone(),
            reason: crate::error::os_message(&e),
        })?;
    }
    sync_dir(dir)?;
    Ok(names.len())
}

pub(super) fn sync_dir(dir: &Path) -> Result<()> {
    // (fsync on a folder makes its entries durable; not supported everywhere)
    if let Ok(f) = File::open(dir) {
        let _ = f.sync_all();
    }
    Ok(())
}
