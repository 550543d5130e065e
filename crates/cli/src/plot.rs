//! Figures as files of an output set ([`kirchhoff_sweep::output`]), like tables: the
//! figures themselves are drawn by [`kirchhoff_figures`] in memory.

use anyhow::Result;
use kirchhoff_figures::plot::{Figure, render_bytes};
use kirchhoff_sweep::output::OutputSet;

/// Renders `fig` into the output set's file `handle` (the format from its extension); a
/// failure to write names the file.
pub fn render(set: &OutputSet, handle: usize, size: (u32, u32), fig: &impl Figure) -> Result<()> {
    let bytes = render_bytes(set.final_path(handle), size, fig)?;
    set.write_file(handle, &bytes)?;
    Ok(())
}
