//! Helpers shared by the end-to-end tests of the `kirchhoff` binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

/// A fresh, empty folder under the system's temporary directory, removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    /// A new folder whose name contains `tag`.
    pub fn new(tag: &str) -> Self {
        static COUNT: AtomicU32 = AtomicU32::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let p =
            std::env::temp_dir().join(format!("kirchhoff-test-{}-{tag}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// Names of the entries in the folder (hidden temporary files included).
    pub fn entries(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs the binary in `dir` with `args`.
pub fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the kirchhoff binary runs")
}

/// A process's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A process's standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs the binary in `dir` with `args`, asserts success and returns its standard output.
pub fn ok(dir: &Path, args: &[&str]) -> String {
    let o = run(dir, args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    stdout(&o)
}

/// Data equality of two record batches (columns, types, values bitwise, nulls), not
/// metadata.
pub fn assert_same_data(a: &arrow_array::RecordBatch, b: &arrow_array::RecordBatch, what: &str) {
    assert_eq!(a.schema().fields(), b.schema().fields(), "{what}: columns");
    assert_eq!(a.num_rows(), b.num_rows(), "{what}: rows");
    for c in 0..a.num_columns() {
        assert_eq!(
            a.column(c).to_data(),
            b.column(c).to_data(),
            "{what}: column {}",
            a.schema().field(c).name()
        );
    }
}

/// Runs the binary in `dir` with `args` and asserts a usage error: exit code 2 and one
/// line on standard error that contains `arg` (the argument or key it names); returns
/// the run for further checks.
pub fn usage_error(dir: &Path, args: &[&str], arg: &str) -> Output {
    let out = run(dir, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(arg), "{args:?}: {err}");
    out
}

/// A float column of record batches (nulls as `None`).
pub fn floats(b: &[arrow_array::RecordBatch], name: &str) -> Vec<Option<f64>> {
    use arrow_array::Array;
    use arrow_array::cast::AsArray;
    use arrow_array::types::Float64Type;
    b.iter()
        .flat_map(|b| {
            let c = b.column_by_name(name).unwrap();
            let c = c.as_primitive::<Float64Type>();
            (0..c.len())
                .map(|k| (!c.is_null(k)).then(|| c.value(k)))
                .collect::<Vec<_>>()
        })
        .collect()
}
