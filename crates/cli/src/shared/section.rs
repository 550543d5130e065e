//! Sections of phase space as the command line spells them (`COORDINATE=VALUE` and a
//! direction), shared by `poincare` (`--plane`, `--direction`, `--axes`) and the orbit
//! commands (`--section`, `--direction`).

use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::ode::Direction;
use kirchhoff_dynamics::trajectory::Plane;
use kirchhoff_floquet::orbit::Section;
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::schema::STATE_COLUMNS as COLUMNS;

/// The index of a coordinate name (`p_a` … `l_c`, case-insensitive, `P_a` too).
pub fn coordinate(arg: &str, name: &str) -> Result<usize> {
    let n = name.trim().to_ascii_lowercase();
    COLUMNS.iter().position(|c| *c == n).ok_or_else(|| {
        usage(format!(
            "{arg}: unknown coordinate '{name}' (one of {})",
            COLUMNS.join(", ")
        ))
    })
}

/// Parses `coordinate=value`, e.g. `l_a=0`.
pub fn parse_plane(s: &str) -> Result<(usize, f64)> {
    let (c, v) = s.split_once('=').ok_or_else(|| {
        usage(format!(
            "--plane: expected COORDINATE=VALUE like l_a=0, got '{s}'"
        ))
    })?;
    let k = coordinate("--plane", c)?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| usage(format!("--plane: '{}' is not a number", v.trim())))?;
    if !v.is_finite() {
        return Err(usage(format!("--plane: {} is not finite", Num(v))));
    }
    Ok((k, v))
}

/// Parses `rising|falling|both`.
pub fn parse_direction(s: &str) -> Result<Direction> {
    match s {
        "rising" => Ok(Direction::Rising),
        "falling" => Ok(Direction::Falling),
        "both" => Ok(Direction::Both),
        _ => Err(usage(format!(
            "--direction: expected rising, falling or both, got '{s}'"
        ))),
    }
}

/// The default plot axes for a plane through coordinate `k`: the other two components
/// of the same vector.
pub fn default_axes(k: usize) -> (usize, usize) {
    let base = if k < 3 { 0 } else { 3 };
    let others: Vec<usize> = (base..base + 3).filter(|&j| j != k).collect();
    (others[0], others[1])
}

/// The section `COORDINATE=VALUE` with its direction.
pub fn section_of(section: &str, direction: &str) -> Result<Section> {
    let (k, value) =
        parse_plane(section).map_err(|e| usage(e.to_string().replace("--plane", "--section")))?;
    Ok(Section {
        plane: Plane::coordinate(k, value).map_err(|e| usage(format!("--section: {e}")))?,
        direction: parse_direction(direction)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse() {
        assert_eq!(parse_plane("l_a=0").unwrap(), (3, 0.0));
        assert_eq!(parse_plane(" P_c = -1.5").unwrap(), (2, -1.5));
        assert!(parse_plane("l_d=0").is_err());
        assert!(parse_plane("l_a").is_err());
        assert!(parse_plane("l_a=nan").is_err());
        assert!(parse_direction("up").is_err());
        assert_eq!(default_axes(3), (4, 5));
        assert_eq!(default_axes(1), (0, 2));
    }
}
