//! The manifest of an output folder.

use super::*;

/// One file entry of the manifest.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct ManifestFile {
    /// The run that wrote it.
    pub run: String,
    /// Its size in bytes.
    pub bytes: u64,
}

/// One run entry of the manifest.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct ManifestRun {
    /// The subcommand.
    pub command: String,
    /// The command line (lossy UTF-8).
    pub command_line: String,
    /// When it committed (UTC, RFC 3339).
    pub committed: String,
    /// The tool version and git commit.
    pub tool_version: String,
    /// The files it wrote into this folder, in declaration order.
    pub files: Vec<String>,
}

/// The manifest of an output folder: which run wrote each file, so that a reader can
/// tell what belongs together (tables also carry their `run_id` in their metadata).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct Manifest {
    /// Format version (1).
    pub version: u32,
    /// File name → entry.
    pub files: BTreeMap<String, ManifestFile>,
    /// Run id → entry (only runs that still own a file).
    pub runs: BTreeMap<String, ManifestRun>,
}

impl Manifest {
    /// Reads the manifest of `dir` (empty if there is none, it cannot be parsed, or it is
    /// not a regular file: a link or a fifo there is never followed or waited on).
    pub fn read(dir: &Path) -> Manifest {
        read_text(&dir.join(MANIFEST_FILE))
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok())
            .unwrap_or_default()
    }
}

/// Refuses an output folder `dir` (named by `arg`) whose manifest kirchhoff could not
/// replace safely: anything there but a writable regular file with one name (a folder,
/// a symbolic link, a fifo, a device, a hard link, a read-only file the user protected).
pub(super) fn check_manifest(dir: &Path, arg: &str) -> Result<()> {
    let path = dir.join(MANIFEST_FILE);
    if let Some(kind) = unsafe_entry(&path, true) {
        return Err(usage(format!(
            "{arg}: '{}' is a {kind}, where kirchhoff keeps the folder's manifest: kirchhoff \
             replaces only a regular file with one name there; remove it or choose another \
             folder",
            path.display()
        )));
    }
    if let Ok(m) = fs::symlink_metadata(&path)
        && read_only(&m)
    {
        return Err(usage(format!(
            "{arg}: '{}' (the folder's manifest) is read-only: kirchhoff updates it with every \
             run; make it writable or choose another folder",
            path.display()
        )));
    }
    Ok(())
}
