//! Provenance recorded in every output table's key-value metadata.

use std::time::{SystemTime, UNIX_EPOCH};

/// The tool version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// The git commit the binary was built from (`-dirty` if the tree had changes).
pub const GIT_COMMIT: &str = env!("KIRCHHOFF_GIT_COMMIT");

/// Current UTC time as RFC 3339 (`2026-12-12T14:26:22Z`).
pub fn now_rfc3339() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // civil from days (H. Hinnant, "chrono-Compatible Low-Level Date Algorithms")
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// The common provenance keys: tool, version, git commit, creation time, command line.
pub fn base_metadata() -> Vec<(String, String)> {
    vec![
        ("tool".into(), "kirchhoff".into()),
        ("tool_version".into(), VERSION.into()),
        ("git_commit".into(), GIT_COMMIT.into()),
        ("created".into(), now_rfc3339()),
        (
            "command_line".into(),
            std::env::args().collect::<Vec<_>>().join(" "),
        ),
    ]
}

#[cfg(test)]
mod tests {
    #[test]
    fn rfc3339_shape() {
        let s = super::now_rfc3339();
        assert_eq!(s.len(), 20);
        assert!(s.starts_with("20") && s.ends_with('Z'));
    }
}
