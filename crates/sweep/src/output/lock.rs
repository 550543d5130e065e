//! The run lock of an output folder.

use super::*;

/// An output folder's run lock: `flock` on `.kirchhoff.lock`, whose content names the
/// holder. Released (and the file removed) on drop.
#[derive(Debug)]
pub(super) struct DirLock {
    file: File,
    path: PathBuf,
    /// The holder recorded by a run that ended without releasing the lock.
    pub(super) stale: Option<String>,
}

/// `pid=… host=… started=… command=…` for this process.
pub(super) fn holder_line(command: &str) -> String {
    format!(
        "pid {} on host {}, started {}, `kirchhoff {command}`",
        std::process::id(),
        crate::provenance::hostname(),
        crate::provenance::now_rfc3339()
    )
}

impl DirLock {
    pub(super) fn acquire(dir: &Path, arg: &str, command: &str) -> Result<Self> {
        let path = dir.join(LOCK_FILE);
        for _ in 0..8 {
            // never through a link out of the folder, never blocking on a fifo, never a
            // file that has another name elsewhere (its content would be overwritten)
            let mut opts = OpenOptions::new();
            opts.read(true).write(true).create(true).truncate(false);
            let mut file = match open_regular(&path, &mut opts, true) {
                Ok(f) => f,
                Err(Refused::Unsafe(kind)) => {
                    return Err(usage(format!(
                        "{arg}: '{}' is a {kind}, where kirchhoff keeps the folder's lock: \
                         kirchhoff opens only regular files with one name in an output folder; \
                         remove it or choose another folder",
                        path.display()
                    )));
                }
                Err(Refused::Io(e)) => {
                    return Err(usage(format!(
                        "{arg}: folder '{}' is not writable ({})",
                        dir.display(),
                        crate::error::os_message(&e)
                    )));
                }
            };
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    let holder = holder.trim();
                    return Err(SweepError::Busy {
                        dir: dir.to_path_buf(),
                        holder: if holder.is_empty() {
                            "a run that is just starting".into()
                        } else {
                            holder.to_string()
                        },
                    });
                }
                Err(fs::TryLockError::Error(e)) => {
                    return Err(SweepError::io(
                        format!("cannot lock '{}'", path.display()),
                        e,
                    ));
                }
            }
            // the holder before us may have removed the file after we opened it: then
            // our lock is on a deleted file and we try again
            let same = match (file.metadata(), fs::symlink_metadata(&path)) {
                (Ok(a), Ok(b)) => dev_ino(&a) == dev_ino(&b),
                _ => false,
            };
            if !same {
                continue;
            }
            let mut old = String::new();
            let _ = file.read_to_string(&mut old);
            let stale = (!old.trim().is_empty()).then(|| old.trim().to_string());
            let line = holder_line(command);
            file.set_len(0)
                .and_then(|()| {
                    use std::io::Seek;
                    file.seek(std::io::SeekFrom::Start(0))?;
                    file.write_all(line.as_bytes())?;
                    file.write_all(b"\n")
                })
                .map_err(|e| SweepError::io(format!("cannot write '{}'", path.display()), e))?;
            return Ok(Self { file, path, stale });
        }
        Err(SweepError::Busy {
            dir: dir.to_path_buf(),
            holder: "runs that keep starting and ending".into(),
        })
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // removed while held: a run that opened it meanwhile sees a deleted file and
        // retries (see acquire)
        let _ = fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}
