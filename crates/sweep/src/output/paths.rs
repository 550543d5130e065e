//! Output paths: a file's identity by device and inode (so `x`, `./x`, `sub/../x` and
//! hard links compare equal), what kind of file is there, and whether it is read-only.

use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};

/// Identifies a folder by its (device, inode); one that does not exist yet by its nearest
/// existing ancestor's and the path below it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct FolderKey {
    ancestor: (u64, u64),
    rest: PathBuf,
}

/// Identifies a file by its folder and its name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct FileKey {
    pub(super) folder: FolderKey,
    pub(super) name: OsString,
}

pub(super) fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

#[cfg(unix)]
pub(super) fn dev_ino(m: &fs::Metadata) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt;
    (m.dev(), m.ino())
}

#[cfg(not(unix))]
pub(super) fn dev_ino(_m: &fs::Metadata) -> (u64, u64) {
    (0, 0)
}

/// What kind of non-regular file `m` is, for messages.
pub(super) fn kind_of(m: &fs::Metadata) -> &'static str {
    let t = m.file_type();
    if t.is_symlink() {
        return "symbolic link";
    }
    if t.is_dir() {
        return "folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "fifo";
        }
        if t.is_char_device() {
            return "character device";
        }
        if t.is_block_device() {
            return "block device";
        }
        if t.is_socket() {
            return "socket";
        }
    }
    "special file"
}

#[cfg(unix)]
pub(super) fn read_only(m: &fs::Metadata) -> bool {
    use std::os::unix::fs::PermissionsExt;
    // the mode bits, not access(2): root may write anything, but a file nobody may
    // write is one the user protected
    m.permissions().mode() & 0o222 == 0
}

#[cfg(not(unix))]
pub(super) fn read_only(m: &fs::Metadata) -> bool {
    m.permissions().readonly()
}

/// The identity of the folder `dir`, which may not exist yet.
pub(super) fn folder_key(dir: &Path) -> std::io::Result<FolderKey> {
    let mut rest = PathBuf::new();
    let mut cur = dir.to_path_buf();
    loop {
        match fs::metadata(&cur) {
            Ok(m) => {
                return Ok(FolderKey {
                    ancestor: dev_ino(&m),
                    rest,
                });
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let Some(last) = cur.file_name().map(PathBuf::from) else {
                    return Err(e);
                };
                rest = last.join(rest);
                cur = folder_of(&cur);
            }
            Err(e) => return Err(e),
        }
    }
}
