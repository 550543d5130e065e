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
    // the git folder as git itself finds it: `.git` in a checkout, elsewhere for a git
    // worktree (where `.git` is a file, and a path under it that does not exist would make
    // cargo rerun this script, and rebuild the crate, on every build)
    let git_dir = |what: &str| {
        Command::new("git")
            .args(["rev-parse", "--path-format=absolute", what])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    // (only paths that exist: cargo treats a missing one as always changed)
    let watch = |path: String| {
        if std::path::Path::new(&path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    };
    if let Some(dir) = git_dir("--git-dir") {
        watch(format!("{dir}/HEAD"));
        watch(format!("{dir}/index"));
    }
    if let Some(common) = git_dir("--git-common-dir") {
        // a branch's commit moves in refs/ (or packed-refs) without HEAD changing
        watch(format!("{common}/packed-refs"));
        watch(format!("{common}/refs/heads"));
    }
}
