//! Figures as files of an output set ([`kirchhoff_sweep::output`]), like tables: the
//! figures themselves are drawn by [`kirchhoff_figures`] in memory.

use crate::usage;
use anyhow::Result;
use kirchhoff_figures::plot::{Figure, Format, render_bytes};
use kirchhoff_sweep::output::OutputSet;

/// Renders `fig` into the output set's file `handle` (the format from its extension); a
/// failure to write names the file.
pub fn render(set: &OutputSet, handle: usize, size: (u32, u32), fig: &impl Figure) -> Result<()> {
    let bytes = render_bytes(set.final_path(handle), size, fig)?;
    set.write_file(handle, &bytes)?;
    Ok(())
}

/// Renders `fig` in `format` into the output set's file `handle`; a failure to write names
/// the file.
pub fn render_format(
    set: &OutputSet,
    handle: usize,
    format: Format,
    size: (u32, u32),
    fig: &impl Figure,
) -> Result<()> {
    let bytes = kirchhoff_figures::plot::render_format(format, size, fig)?;
    set.write_file(handle, &bytes)?;
    Ok(())
}

/// The formats of `arg`, a comma-separated list of `svg`, `png`, `pdf` (each at most
/// once), in the order they are written (svg, png, pdf whatever the order given).
pub fn formats(arg: &str, list: &str) -> Result<Vec<Format>> {
    let mut given = vec![];
    for name in list.split(',').map(str::trim) {
        let Some(f) = Format::from_name(name) else {
            return Err(usage(format!(
                "{arg}: '{name}' is not a figure format (allowed: svg, png, pdf, comma-separated)"
            )));
        };
        if given.contains(&f) {
            return Err(usage(format!("{arg}: '{name}' is given twice")));
        }
        given.push(f);
    }
    Ok(Format::ALL
        .into_iter()
        .filter(|f| given.contains(f))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regress_format_lists() {
        use Format::{Pdf, Png, Svg};
        assert_eq!(formats("--format", "svg,png").unwrap(), [Svg, Png]);
        assert_eq!(formats("--format", "pdf, svg").unwrap(), [Svg, Pdf]);
        assert_eq!(formats("--format", "png,pdf,svg").unwrap(), [Svg, Png, Pdf]);
        for (bad, msg) in [
            (
                "svg,jpg",
                "--format: 'jpg' is not a figure format (allowed: svg, png, pdf, comma-separated)",
            ),
            (
                "svg,,png",
                "--format: '' is not a figure format (allowed: svg, png, pdf, comma-separated)",
            ),
            (
                "PDF",
                "--format: 'PDF' is not a figure format (allowed: svg, png, pdf, comma-separated)",
            ),
            ("png,svg,png", "--format: 'png' is given twice"),
        ] {
            let e = formats("--format", bad).unwrap_err();
            assert!(crate::report::is_usage(&e), "{bad}");
            assert_eq!(crate::report::message(&e), msg);
        }
    }
}
