//! Provenance recorded in every output table's key-value metadata.

use crate::plan::Plan;
use crate::spec::SpecFile;
use kirchhoff_dynamics::Body;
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

/// The common provenance keys: tool, version, git commit, creation time, command line,
/// and the batched kernel with how it was chosen ([`crate::kernel::provenance_entries`]).
pub fn base_metadata() -> Vec<(String, String)> {
    let mut meta = vec![
        ("tool".into(), "kirchhoff".into()),
        ("tool_version".into(), VERSION.into()),
        ("git_commit".into(), GIT_COMMIT.into()),
        ("created".into(), now_rfc3339()),
        ("command_line".into(), command_line()),
    ];
    meta.extend(crate::kernel::provenance_entries());
    meta
}

/// The command line, space-separated (lossy: a non-UTF-8 argument is recorded, not a
/// reason to fail).
pub fn command_line() -> String {
    std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}

/// This machine's host name (`unknown` if it cannot be read).
pub fn hostname() -> String {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .find_map(|p| std::fs::read_to_string(p).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// Body parameters as provenance metadata (JSON).
pub fn body_json(body: &Body) -> serde_json::Value {
    let mut o = serde_json::json!({
        "M": body.m(),
        "I": body.i(),
        "S": body.s(),
    });
    if let Some(e) = body.ellipsoid_params() {
        o["ellipsoid"] = serde_json::json!({
            "a": e.a, "b": e.b, "c": e.c, "rho_s": e.rho_s, "rho_f": e.rho_f
        });
    }
    if let Some(ms) = body.solid_mass() {
        o["M_s"] = ms.into();
    }
    o
}

/// Floats for a JSON object, finite or flagged: a finite value is a number; any other is
/// `null` with its reason recorded under its key, and [`JsonFloats::finish`] adds the
/// reasons as the object's `"non_finite"` member. (JSON has no NaN or infinity, and a bare
/// `null` would pass an overflow off as a missing value.)
#[derive(Debug, Default)]
pub struct JsonFloats {
    flags: serde_json::Map<String, serde_json::Value>,
}

impl JsonFloats {
    /// `v` as JSON; if it is not finite, `null`, recording `why` (and the value) for `key`.
    pub fn num(&mut self, key: &str, v: f64, why: &str) -> serde_json::Value {
        if v.is_finite() {
            return v.into();
        }
        self.flags
            .entry(key.to_string())
            .or_insert_with(|| format!("{v}: {why}").into());
        serde_json::Value::Null
    }

    /// Adds `"non_finite": {key: reason, …}` to `obj` (an object) if any value was flagged.
    pub fn finish(self, obj: &mut serde_json::Value) {
        if !self.flags.is_empty() {
            obj["non_finite"] = serde_json::Value::Object(self.flags);
        }
    }
}

/// A float as JSON, `null` when not finite (for values finite by construction; where a
/// value may not be, [`JsonFloats`] says why it is null).
pub fn jnum(v: f64) -> serde_json::Value {
    if v.is_finite() {
        v.into()
    } else {
        serde_json::Value::Null
    }
}

/// Provenance of a plan's tables: the common keys, the spec (path and text), the run's
/// name, the bodies, the energy and the tolerances.
pub fn plan_metadata(spec: &SpecFile, plan: &Plan) -> Vec<(String, String)> {
    let mut meta = base_metadata();
    meta.push(("spec_path".into(), spec.path.display().to_string()));
    meta.push(("spec".into(), spec.text.clone()));
    meta.push(("name".into(), plan.name.clone()));
    let bodies: Vec<_> = plan.bodies.iter().map(|b| body_json(&b.body)).collect();
    meta.push((
        "bodies".into(),
        serde_json::Value::Array(bodies).to_string(),
    ));
    meta.push(("energy".into(), plan.energy.to_string()));
    meta.push(("rtol".into(), plan.rtol.to_string()));
    meta.push(("boundary_rtol".into(), plan.boundary_rtol.to_string()));
    meta.push(("boundary_r_tol".into(), plan.boundary_r_tol.to_string()));
    meta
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
