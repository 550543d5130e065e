//! The structure of a body's zone map as text, and classes of bodies sharing it.
//!
//! A body's **sequence** is the ordered list of its numbered zones' unstable-mode sets
//! (fine windows are counted, not listed), e.g. `T_b | T_b T_c | T_c | - | …` (`-` for a
//! zone where every mode is stable), with the body's own mode names.
//!
//! Mode names follow the body's axes: `T_j` rotates about axis `j`; `F_jk` flutters
//! about `j` with `k` the in-plane axis of larger `M`. A body whose axes are relabelled
//! has the same zones with relabelled names. Its **canonical sequence** renames the axes
//! by increasing `M` (ties by increasing `I`, then by axis) to `a, b, c`, the paper's
//! convention `M_a < M_b < M_c`, and lists each set in the paper's mode order
//! (`T_a T_b T_c F_bc F_cb F_ac`): relabelled bodies share it. Bodies with the same
//! canonical sequence share a **class**, an id derived from that text alone (so it is
//! the same in any shard or run).
//!
//! A **partial** map (some mode's stability unknown somewhere: points failed,
//! [`ZoneMap::is_partial`]) has no canonical sequence and no class: its zones are not
//! known, so it is not counted with any class; its sequence marks the unknown modes with
//! `?`, and the atlas gives the body `status = partial`.

use crate::zones::ZoneMap;
use kirchhoff_dynamics::Body;

/// The paper's mode order, for listing canonical sets.
const ORDER: [&str; 6] = ["T_a", "T_b", "T_c", "F_bc", "F_cb", "F_ac"];

/// `-` for an empty set, else the names separated by spaces.
fn set_text(names: &[String]) -> String {
    if names.is_empty() {
        "-".into()
    } else {
        names.join(" ")
    }
}

/// The body's sequence: its zones' unstable sets with its own mode names; in a partial
/// map, a mode whose stability is unknown in a zone follows with a `?` (`T_b T_c?`).
pub fn sequence(map: &ZoneMap) -> String {
    map.zones
        .iter()
        .filter(|z| !z.window)
        .map(|z| {
            let unknown = z.unknown.iter().map(|s| format!("{s}?"));
            set_text(
                &z.unstable
                    .iter()
                    .map(|s| s.to_string())
                    .chain(unknown)
                    .collect::<Vec<_>>(),
            )
        })
        .collect::<Vec<_>>()
        .join(" | ")
}

/// The letter each axis gets in the canonical labelling (by increasing `M`, then `I`,
/// then axis index).
pub fn canonical_letters(body: &Body) -> [char; 3] {
    let (m, i) = (body.m_diag(), body.i_diag());
    let mut axes = [0usize, 1, 2];
    axes.sort_by(|&p, &q| {
        m[p].total_cmp(&m[q])
            .then(i[p].total_cmp(&i[q]))
            .then(p.cmp(&q))
    });
    let mut letters = ['a'; 3];
    for (rank, &axis) in axes.iter().enumerate() {
        letters[axis] = ['a', 'b', 'c'][rank];
    }
    letters
}

/// A mode name (`T_b`, `F_ca`) with its axis letters renamed by `letters`.
pub fn relabel(name: &str, letters: &[char; 3]) -> String {
    let map = |c: char| match c {
        'a' => letters[0],
        'b' => letters[1],
        'c' => letters[2],
        other => other,
    };
    let mut out = String::with_capacity(name.len());
    for (k, c) in name.chars().enumerate() {
        out.push(if k >= 2 { map(c) } else { c });
    }
    out
}

fn order_key(name: &str) -> (usize, String) {
    (
        ORDER.iter().position(|o| *o == name).unwrap_or(ORDER.len()),
        name.to_string(),
    )
}

/// The canonical sequence (see the module documentation).
pub fn canonical_sequence(map: &ZoneMap, body: &Body) -> String {
    let letters = canonical_letters(body);
    map.zones
        .iter()
        .filter(|z| !z.window)
        .map(|z| {
            let mut names: Vec<String> = z.unstable.iter().map(|n| relabel(n, &letters)).collect();
            names.sort_by_key(|n| order_key(n));
            set_text(&names)
        })
        .collect::<Vec<_>>()
        .join(" | ")
}

/// The class id of a canonical sequence: 12 hex digits of its 64-bit FNV-1a hash.
pub fn class_id(canonical: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in canonical.bytes() {
        h ^= u64::from(byte);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{:012x}", h >> 16)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relabelling_maps_letters_after_the_prefix() {
        let l = ['c', 'a', 'b'];
        assert_eq!(relabel("T_a", &l), "T_c");
        assert_eq!(relabel("F_bc", &l), "F_ab");
        assert_eq!(relabel("F_ac", &l), "F_cb");
    }

    #[test]
    fn paper_body_is_its_own_canonical_labelling() {
        assert_eq!(canonical_letters(&Body::paper()), ['a', 'b', 'c']);
        // M = (M_c, M_a, M_b) of the paper's: axis 1 is the lightest
        let m = Body::paper().m_diag();
        let i = Body::paper().i_diag();
        let b = Body::diagonal([m[2], m[0], m[1]], [i[2], i[0], i[1]]).unwrap();
        assert_eq!(canonical_letters(&b), ['c', 'a', 'b']);
    }

    #[test]
    fn class_ids_are_stable_and_distinct() {
        assert_eq!(class_id("T_b | -"), class_id("T_b | -"));
        assert_ne!(class_id("T_b | -"), class_id("T_c | -"));
        assert_eq!(class_id("").len(), 12);
    }
}
