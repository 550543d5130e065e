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

/// Why a file in an output folder was not opened.
#[derive(Debug)]
pub(crate) enum Refused {
    /// The operating system refused (missing, permissions, a full disk...).
    Io(std::io::Error),
    /// Something other than a regular file with one name is there (what, for messages:
    /// "symbolic link", "fifo", "folder", "file with 2 hard links"...).
    Unsafe(String),
}

/// Opens `path` with `opts` only if it is (or, created, becomes) a regular file with one
/// name: `O_NOFOLLOW` (a symbolic link, dangling or not, is refused rather than followed
/// out of the folder) and `O_NONBLOCK` (a fifo or device opens at once instead of
/// blocking), then the type and link count are checked on the open descriptor (so
/// nothing can be swapped in between a check and the open). With `single_link` false, a
/// regular file with several hard links is accepted (for read-only uses).
pub(crate) fn open_regular(
    path: &Path,
    opts: &mut fs::OpenOptions,
    single_link: bool,
) -> Result<fs::File, Refused> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK | libc::O_NOCTTY);
    }
    match opts.open(path) {
        Ok(f) => {
            let m = f.metadata().map_err(Refused::Io)?;
            if !m.is_file() {
                return Err(Refused::Unsafe(kind_of(&m).to_string()));
            }
            let links = link_count(&m);
            if single_link && links > 1 {
                return Err(Refused::Unsafe(format!("file with {links} hard links")));
            }
            Ok(f)
        }
        Err(e) => match fs::symlink_metadata(path) {
            // ELOOP of O_NOFOLLOW, ENXIO of a fifo without a reader, EISDIR...: say what
            Ok(m) if !m.file_type().is_file() => Err(Refused::Unsafe(kind_of(&m).to_string())),
            _ => Err(Refused::Io(e)),
        },
    }
}

/// Opens `path` for reading if it is a regular file (any number of hard links): never
/// follows a final symbolic link, never blocks on a fifo. Errors are I/O errors (a
/// refused kind is `InvalidInput` naming it), for callers that report them as such.
pub fn open_for_reading(path: &Path) -> std::io::Result<fs::File> {
    match open_regular(path, fs::OpenOptions::new().read(true), false) {
        Ok(f) => Ok(f),
        Err(Refused::Io(e)) => Err(e),
        Err(Refused::Unsafe(kind)) => Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("a {kind}, not a regular file"),
        )),
    }
}

/// The text of the regular file `path` (see [`open_for_reading`]).
pub fn read_text(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut s = String::new();
    open_for_reading(path)?.read_to_string(&mut s)?;
    Ok(s)
}

#[cfg(unix)]
fn link_count(m: &fs::Metadata) -> u64 {
    use std::os::unix::fs::MetadataExt;
    m.nlink()
}

#[cfg(not(unix))]
fn link_count(_m: &fs::Metadata) -> u64 {
    1
}

/// What an existing entry at `path` is when it is not something kirchhoff may replace
/// (anything but a regular file; with `single_link`, a regular file with one name),
/// `None` when it is absent or replaceable.
pub(super) fn unsafe_entry(path: &Path, single_link: bool) -> Option<String> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() => {
            let n = link_count(&m);
            (single_link && n > 1).then(|| format!("file with {n} hard links"))
        }
        Ok(m) => Some(kind_of(&m).to_string()),
        Err(_) => None,
    }
}
