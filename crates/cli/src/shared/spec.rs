//! Checks of a spec that several commands make.

use anyhow::Result;
use kirchhoff_sweep::spec::SpecFile;

/// Refuses an atlas's spec (one with an `[atlas]` table) for a command of one body,
/// which would ignore the table.
pub fn refuse_atlas(spec: &SpecFile, command: &str) -> Result<()> {
    if spec.spec.atlas.is_some() {
        return Err(spec
            .error_at(
                None,
                "atlas",
                format!(
                    "an atlas's spec: `kirchhoff {command}` would ignore its [atlas] table \
                     (run `kirchhoff atlas`, or remove the table)"
                ),
            )
            .into());
    }
    Ok(())
}
