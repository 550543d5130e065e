//! Records the git commit of the build for the provenance metadata of output tables.
use std::process::Command;

fn main() {
    let commit = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let dirty = Command::new("git")
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .map(|o| !o.stdout.is_empty())
        .unwrap_or(false);
    let suffix = if dirty { "-dirty" } else { "" };
    println!("cargo:rustc-env=KIRCHHOFF_GIT_COMMIT={commit}{suffix}");
    // where git keeps them: `.git/` in a checkout, elsewhere in a worktree (whose `.git`
    // is a file; a path that does not exist would rerun this script on every build)
    for file in ["HEAD", "index"] {
        let path = Command::new("git")
            .args(["rev-parse", "--path-format=absolute", "--git-path", file])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
        match path {
            Some(p) if !p.is_empty() => println!("cargo:rerun-if-changed={p}"),
            _ => println!("cargo:rerun-if-changed=../../.git/{file}"),
        }
    }
}
