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

/// Refuses a spec with a `[zones]` table for `kirchhoff sweep` (and its Slurm job), which
/// numbers no zones and would ignore it.
pub fn refuse_zones(spec: &SpecFile) -> Result<()> {
    if spec.spec.zones.is_some() {
        return Err(spec
            .error_at(
                None,
                "zones",
                "`kirchhoff sweep` numbers no zones and would ignore the [zones] table (run \
                 `kirchhoff zones`, or remove the table)",
            )
            .into());
    }
    Ok(())
}
