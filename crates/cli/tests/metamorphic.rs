//! Metamorphic tests of every command that computes (`floquet`, `pure`, `zones`, `atlas`,
//! `orbits`, `orbit continue`, `trajectory`, `lyapunov`), run by the binary: the exact
//! symmetries of the Kirchhoff equations (DESIGN.md §9) must map one run's results onto
//! another's.
//!
//! - **Density** `ρ → sρ` (both densities): `M, I → sM, sI`; at fixed `(P, L)` the energy
//!   is `E/s`, every time `s·t`, every `r = P·P/E` is `s·r`; `Tr C`, multipliers, `μ` are
//!   the same. At a fixed energy (as `orbits` and `orbit continue` work, `E = 1`) the
//!   states scale by `√s` and times by `√s`.
//! - **Size** (semi-axes `× k`): `M ∝ k³`, `I ∝ k⁵`; `(P, L, t) → (P, kL, k⁴t)` maps
//!   solutions to solutions with `E → k⁻³E`, so `r → k³r`.
//! - **Energy** `(P, L) → σ(P, L)`, `t → t/σ`: `E → σ²E`, `r` the same, times `∝ 1/√E`.
//! - **Relabelling** the axes cyclically, `(a, b, c) → (b, c, a)` (the new `a` is the old
//!   `b`): the old axis `a, b, c` is the new `c, a, b`, states permute the same way, and
//!   the modes map by renaming their axes: `T_a → T_c`, `T_b → T_a`, `T_c → T_b`,
//!   `F_bc → F_ab` (rotation about the old `b` = new `a`, flutter axis the old `c` = new
//!   `b`), `F_cb → F_ba`, `F_ac → F_cb`. A swap of two axes is a reflection: `P` permutes,
//!   `L` (a pseudovector) permutes and changes sign.
//!
//! Scalings by powers of 2 change every product and quotient by exact powers of 2, but
//! the integrator's error control (`atol = rtol`) is not covariant under scaling, so the
//! results agree to `1e-9` relative, not bitwise (measured: about `1e-12`), at integration
//! tolerances of `1e-12`–`1e-13`. Bitwise where the arithmetic is the same: `floquet`'s
//! energy scaling (it computes at `E = 1` and scales by `1/√E = 1/2`), and the orbits' `r`
//! under densities × 2 (the unit body is bitwise the same).

mod common;
use arrow_array::cast::AsArray;
use arrow_array::{Array, ArrayRef, RecordBatch};
use common::{TempDir, ok};
use serde_json::Value;
use std::path::Path;

/// Agreement of results that went through different rounding (see the module docs).
const REL: f64 = 1e-9;

#[track_caller]
fn close(a: f64, b: f64, rel: f64, what: &str) {
    let scale = a.abs().max(b.abs());
    assert!(
        (a - b).abs() <= rel * scale || a == b,
        "{what}: {a} vs {b} (rel {:e})",
        (a - b).abs() / scale
    );
}

fn json(dir: &Path, args: &[&str]) -> Value {
    serde_json::from_str(&ok(dir, args)).expect("JSON on stdout")
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn batches(path: &Path) -> Vec<RecordBatch> {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect()
}

fn column(path: &Path, name: &str) -> Vec<ArrayRef> {
    batches(path)
        .iter()
        .map(|b| {
            b.column_by_name(name)
                .unwrap_or_else(|| panic!("{}: no column {name}", path.display()))
                .clone()
        })
        .collect()
}

/// A float column (nulls as NaN).
fn floats(path: &Path, name: &str) -> Vec<f64> {
    column(path, name)
        .iter()
        .flat_map(|c| {
            let c = c.as_primitive::<arrow_array::types::Float64Type>();
            (0..c.len())
                .map(|k| if c.is_null(k) { f64::NAN } else { c.value(k) })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// A string column, plain or dictionary encoded (nulls as ""), or a list of strings
/// (each list comma joined).
fn strings(path: &Path, name: &str) -> Vec<String> {
    column(path, name)
        .iter()
        .flat_map(|c| {
            if let Some(l) = c.as_list_opt::<i32>() {
                return (0..l.len())
                    .map(|k| {
                        let v = l.value(k);
                        let v = v.as_string::<i32>();
                        let items: Vec<&str> = v.iter().map(|s| s.unwrap()).collect();
                        items.join(",")
                    })
                    .collect::<Vec<_>>();
            }
            let (values, keys): (_, Vec<Option<usize>>) = if let Some(d) = c.as_any_dictionary_opt()
            {
                let keys = d.normalized_keys();
                let k = (0..c.len())
                    .map(|i| (!c.is_null(i)).then(|| keys[i]))
                    .collect();
                (d.values().clone(), k)
            } else {
                (
                    c.clone(),
                    (0..c.len()).map(|i| (!c.is_null(i)).then_some(i)).collect(),
                )
            };
            let v = values.as_string::<i32>();
            keys.into_iter()
                .map(|k| k.map_or(String::new(), |k| v.value(k).to_string()))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The body flags of an ellipsoid.
fn body(a: f64, b: f64, c: f64, rho: f64) -> Vec<String> {
    [
        ("--a", a),
        ("--b", b),
        ("--c", c),
        ("--rho-s", rho),
        ("--rho-f", rho),
    ]
    .iter()
    .flat_map(|(k, v)| [k.to_string(), format!("{v:e}")])
    .collect()
}

fn with<'a>(args: &[&'a str], extra: &'a [String]) -> Vec<&'a str> {
    args.iter()
        .copied()
        .chain(extra.iter().map(String::as_str))
        .collect()
}

/// The paper's body (1, 0.8, 0.6, unit densities).
const PAPER: (f64, f64, f64) = (1.0, 0.8, 0.6);

/// The mode of the cyclically relabelled body `(b, c, a)` that is `mode` of `(a, b, c)`
/// (see the module docs).
fn relabel(text: &str) -> String {
    let new_axis = |c: char| match c {
        'a' => 'c',
        'b' => 'a',
        'c' => 'b',
        x => x,
    };
    // only the words that are mode names (`T_a`, `F_bc`) or axes
    let word = |w: &str| {
        let is_mode = (w.starts_with("T_") && w.len() == 3)
            || (w.starts_with("F_") && w.len() == 4)
            || (w.len() == 1 && "abc".contains(w));
        if is_mode {
            w.chars().map(new_axis).collect()
        } else {
            w.to_string()
        }
    };
    text.split(' ').map(word).collect::<Vec<_>>().join(" ")
}

/// The state of the relabelled body: old axis `a, b, c` is new `c, a, b`.
fn relabel_state(x: [f64; 3]) -> [f64; 3] {
    [x[1], x[2], x[0]]
}

fn triple(x: [f64; 3]) -> String {
    format!("{:e},{:e},{:e}", x[0], x[1], x[2])
}

// ---------------------------------------------------------------- floquet

fn floquet(dir: &Path, mode: &str, ratio: f64, energy: f64, b: &[String]) -> Value {
    let (r, e) = (format!("{ratio:e}"), format!("{energy:e}"));
    json(
        dir,
        &with(
            &[
                "floquet", "--mode", mode, "--ratio", &r, "--energy", &e, "--rtol", "1e-12",
                "--json",
            ],
            b,
        ),
    )
}

/// `floquet` under all four symmetries, on a tumbling and a fluttering mode of the paper's
/// body. The energy scaling is bitwise (the computation runs at `E = 1` and is scaled by
/// `1/√E = 1/2` exactly); density scaling by 2 with `E/2` scales the period by exactly 2.
#[test]
fn metamorphic_floquet_density_size_energy_and_relabelling() {
    let d = TempDir::new("meta-floquet");
    let (a, b, c) = PAPER;
    for (mode, r) in [("T_c", 3.9231), ("F_bc", 6.2)] {
        let base = floquet(d.path(), mode, r, 1.0, &body(a, b, c, 1.0));
        let trace = num(&base["trace"]);
        let period = num(&base["period"]);
        let mu = num(&base["mu"]);
        // energy × 4: r the same, times / 2, λ × 2 (bitwise)
        let e4 = floquet(d.path(), mode, r, 4.0, &body(a, b, c, 1.0));
        assert_eq!(num(&e4["trace"]), trace, "{mode}: energy");
        assert_eq!(num(&e4["period"]), period / 2.0, "{mode}: energy");
        assert_eq!(num(&e4["lambda"]), 2.0 * num(&base["lambda"]), "{mode}");
        // densities × s at E/s: r × s, times × s
        for s in [2.0, 0.5] {
            let v = floquet(d.path(), mode, s * r, 1.0 / s, &body(a, b, c, s));
            close(
                num(&v["trace"]),
                trace,
                REL,
                &format!("{mode}: density {s} trace"),
            );
            close(
                num(&v["period"]),
                s * period,
                REL,
                &format!("{mode}: density {s}"),
            );
            close(num(&v["mu"]), mu, REL, &format!("{mode}: density {s} mu"));
            assert_eq!(v["stability"], base["stability"]);
        }
        // size × 2 at E/8: r × 8, times × 16
        let v = floquet(
            d.path(),
            mode,
            8.0 * r,
            1.0 / 8.0,
            &body(2.0 * a, 2.0 * b, 2.0 * c, 1.0),
        );
        close(num(&v["trace"]), trace, REL, &format!("{mode}: size trace"));
        close(
            num(&v["period"]),
            16.0 * period,
            REL,
            &format!("{mode}: size period"),
        );
        // relabelled axes
        let v = floquet(d.path(), &relabel(mode), r, 1.0, &body(b, c, a, 1.0));
        close(
            num(&v["trace"]),
            trace,
            REL,
            &format!("{mode}: relabelled trace"),
        );
        close(
            num(&v["period"]),
            period,
            REL,
            &format!("{mode}: relabelled period"),
        );
    }
}

// ---------------------------------------------------------------- pure

fn pure(dir: &Path, axis: &str, ratio: f64, p: f64, b: &[String]) -> Vec<f64> {
    let (r, p) = (format!("{ratio:e}"), format!("{p:e}"));
    let v = json(
        dir,
        &with(
            &["pure", "--axis", axis, "--ratio", &r, "--p", &p, "--json"],
            b,
        ),
    );
    let mut e: Vec<f64> = v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|z| [num(&z[0]), num(&z[1])])
        .collect();
    e.push(num(&v["max_re_lambda"]));
    e
}

/// `pure` (closed-form eigenvalues, rates in 1/time): density × s at fixed `P, L/P`
/// divides them by `s`, size × 2 (`L/P × 2`) by 16, `P × 2` (energy × 4) multiplies them
/// by 2; relabelling maps the axis. Bitwise for the powers of 2 (each eigenvalue is a
/// square root of products of `P, L, 1/M, 1/I`).
#[test]
fn metamorphic_pure_density_size_energy_and_relabelling() {
    let d = TempDir::new("meta-pure");
    let (a, b, c) = PAPER;
    for (axis, ratio) in [("a", 0.3333), ("b", 0.7), ("c", 1.3)] {
        let base = pure(d.path(), axis, ratio, 1.0, &body(a, b, c, 1.0));
        let cmp = |v: &[f64], f: f64, what: &str, bitwise: bool| {
            for (x, y) in v.iter().zip(&base) {
                if bitwise {
                    assert_eq!(*x, f * y, "{axis} {what}: {v:?} vs {base:?}");
                } else {
                    close(*x, f * y, REL, &format!("{axis} {what}"));
                }
            }
        };
        for s in [2.0, 0.5] {
            let v = pure(d.path(), axis, ratio, 1.0, &body(a, b, c, s));
            cmp(&v, 1.0 / s, &format!("density {s}"), false);
        }
        let v = pure(
            d.path(),
            axis,
            2.0 * ratio,
            1.0,
            &body(2.0 * a, 2.0 * b, 2.0 * c, 1.0),
        );
        cmp(&v, 1.0 / 16.0, "size 2", false);
        let v = pure(d.path(), axis, ratio, 2.0, &body(a, b, c, 1.0));
        cmp(&v, 2.0, "energy 4", false);
        let v = pure(d.path(), &relabel(axis), ratio, 1.0, &body(b, c, a, 1.0));
        cmp(&v, 1.0, "relabelled", false);
    }
}

// ---------------------------------------------------------------- zones

fn zones_spec(a: f64, b: f64, c: f64, rho: f64, energy: f64) -> String {
    format!(
        "name = \"meta\"\nenergy = {energy:e}\nmodes = \"all\"\n[body]\na = {a:e}\nb = {b:e}\n\
         c = {c:e}\nrho_s = {rho:e}\nrho_f = {rho:e}\n[ratio]\nexistence = 120\n\
         end_points = 120\nend_min = 1e-10\n"
    )
}

/// The boundaries `(mode, kind, r, check_offset)` and zones `(number, r_lo, r_hi)` of a
/// zones run, sorted by `r` then mode.
type ZoneRows = (
    Vec<(String, String, f64, f64)>,
    Vec<(i64, f64, f64, String)>,
);

fn zones(dir: &Path, tag: &str, spec: &str) -> ZoneRows {
    let (s, o) = (format!("{tag}.toml"), format!("out-{tag}"));
    std::fs::write(dir.join(&s), spec).unwrap();
    ok(
        dir,
        &["zones", &s, "--out", &o, "--no-plot", "--threads", "2"],
    );
    let bp = dir.join(&o).join("zone-boundaries.parquet");
    let mut bs: Vec<_> = strings(&bp, "mode")
        .into_iter()
        .zip(strings(&bp, "kind"))
        .zip(floats(&bp, "r"))
        .zip(floats(&bp, "check_offset"))
        .map(|(((m, k), r), h)| (m, k, r, h))
        .collect();
    bs.sort_by(|x, y| x.2.total_cmp(&y.2).then(x.0.cmp(&y.0)));
    let zp = dir.join(&o).join("zones.parquet");
    let numbers = column(&zp, "number")
        .iter()
        .flat_map(|c| {
            let c = c.as_primitive::<arrow_array::types::Int64Type>();
            c.values().to_vec()
        })
        .collect::<Vec<_>>();
    let zs = numbers
        .into_iter()
        .zip(floats(&zp, "r_lo"))
        .zip(floats(&zp, "r_hi"))
        .zip(strings(&zp, "modes_unstable"))
        .map(|(((n, lo), hi), u)| (n, lo, hi, u))
        .collect();
    (bs, zs)
}

#[track_caller]
fn same_zones(
    base: &ZoneRows,
    other: &ZoneRows,
    f: f64,
    rename: &dyn Fn(&str) -> String,
    what: &str,
) {
    // the boundaries of the other body in the base's order once renamed (ties in r keep
    // the order of the names)
    let mut renamed: Vec<_> = base
        .0
        .iter()
        .map(|x| (rename(&x.0), x.1.clone(), x.2, x.3))
        .collect();
    renamed.sort_by(|x, y| x.2.total_cmp(&y.2).then(x.0.cmp(&y.0)));
    assert_eq!(renamed.len(), other.0.len(), "{what}: boundaries");
    for (x, y) in renamed.iter().zip(&other.0) {
        assert_eq!((&x.0, &x.1), (&y.0, &y.1), "{what}: {x:?} vs {y:?}");
        close(f * x.2, y.2, REL, &format!("{what}: {} {} r", x.0, x.1));
        if x.3.is_finite() || y.3.is_finite() {
            close(f * x.3, y.3, REL, &format!("{what}: {} check_offset", x.0));
        }
    }
    assert_eq!(base.1.len(), other.1.len(), "{what}: zones");
    for (x, y) in base.1.iter().zip(&other.1) {
        assert_eq!(x.0, y.0, "{what}: zone numbers");
        close(f * x.1, y.1, REL, &format!("{what}: zone {} r_lo", x.0));
        close(f * x.2, y.2, REL, &format!("{what}: zone {} r_hi", x.0));
        let unstable: Vec<String> =
            x.3.split(',')
                .filter(|m| !m.is_empty())
                .map(rename)
                .collect();
        let mut a = unstable.clone();
        a.sort();
        let mut b: Vec<String> =
            y.3.split(',')
                .filter(|m| !m.is_empty())
                .map(String::from)
                .collect();
        b.sort();
        assert_eq!(a, b, "{what}: zone {} unstable modes", x.0);
    }
}

/// `zones`: every boundary's `r` (and the check offset) × `s` under densities × s, × 8
/// under size × 2, unchanged under energy × 4; the zone numbers and the unstable modes
/// the same; relabelled axes rename the modes.
#[test]
fn metamorphic_zones_density_size_energy_and_relabelling() {
    let d = TempDir::new("meta-zones");
    let (a, b, c) = PAPER;
    let id = |m: &str| m.to_string();
    let base = zones(d.path(), "base", &zones_spec(a, b, c, 1.0, 1.0));
    for s in [2.0, 0.5] {
        let v = zones(d.path(), &format!("rho{s}"), &zones_spec(a, b, c, s, 1.0));
        same_zones(&base, &v, s, &id, &format!("density {s}"));
    }
    let v = zones(
        d.path(),
        "size",
        &zones_spec(2.0 * a, 2.0 * b, 2.0 * c, 1.0, 1.0),
    );
    same_zones(&base, &v, 8.0, &id, "size 2");
    let v = zones(d.path(), "energy", &zones_spec(a, b, c, 1.0, 4.0));
    same_zones(&base, &v, 1.0, &id, "energy 4");
    let v = zones(d.path(), "relabel", &zones_spec(b, c, a, 1.0, 1.0));
    same_zones(&base, &v, 1.0, &|m| relabel(m), "relabelled");
}

// ---------------------------------------------------------------- atlas

fn atlas_spec(k: f64, rho: f64) -> String {
    format!(
        "name = \"meta\"\nmodes = \"all\"\n[body]\na = {a:e}\nb = {b:e}\nc = {c:e}\n\
         rho_s = {rho:e}\nrho_f = {rho:e}\n[ratio]\nexistence = 60\nend_points = 60\n\
         end_min = 1e-10\n[atlas]\nb_over_a = {{ values = [0.6, 0.8] }}\n\
         c_over_b = 0.75\n[atlas.families.density]\nparam = \"density_ratio\"\n\
         logspace = [0.5, 2.0, 3]\ncurves = true\ndiscovery_p = 6\n",
        a = k,
        b = 0.8 * k,
        c = 0.6 * k
    )
}

fn atlas(dir: &Path, tag: &str, k: f64, rho: f64) -> std::path::PathBuf {
    std::fs::write(dir.join(format!("{tag}.toml")), atlas_spec(k, rho)).unwrap();
    ok(
        dir,
        &[
            "atlas",
            &format!("{tag}.toml"),
            "--out",
            tag,
            "--no-plot",
            "--threads",
            "2",
        ],
    );
    dir.join(tag)
}

fn atlas_table(dir: &Path, f: &str) -> std::path::PathBuf {
    dir.join(format!("atlas-{f}.parquet"))
}

/// The traced curves' codimension-2 events `(kind, p, r)`, sorted by kind then `p`.
fn atlas_events(dir: &Path) -> Vec<(String, f64, f64)> {
    let fl = atlas_table(dir, "events");
    let mut v: Vec<_> = strings(&fl, "kind")
        .into_iter()
        .zip(floats(&fl, "p"))
        .zip(floats(&fl, "r"))
        .map(|((k, p), r)| (k, p, r))
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    v
}

/// The atlas of `two` is that of `one` with every `r` × `f`: the classes, every
/// boundary, every curve point (the same number of points, the same curves) and every
/// codimension-2 event, to `REL`; the curves' points and events bitwise if `bitwise`.
#[track_caller]
fn same_atlas(one: &Path, two: &Path, f: f64, bitwise: bool, what: &str) {
    let cmp = |x: f64, y: f64, what: &str| {
        if bitwise {
            assert!(x == y || (x.is_nan() && y.is_nan()), "{what}: {x} vs {y}");
        } else {
            close(x, y, REL, what);
        }
    };
    let t = atlas_table;
    assert_eq!(
        strings(&t(one, "bodies"), "class"),
        strings(&t(two, "bodies"), "class"),
        "{what}: classes"
    );
    for (x, y) in floats(&t(one, "bodies"), "m_a")
        .iter()
        .zip(floats(&t(two, "bodies"), "m_a"))
    {
        close(f * x, y, REL, &format!("{what}: m_a"));
    }
    let (x, y) = (
        floats(&t(one, "boundaries"), "r"),
        floats(&t(two, "boundaries"), "r"),
    );
    assert_eq!(x.len(), y.len(), "{what}: boundaries: rows");
    for (k, (x, y)) in x.iter().zip(&y).enumerate() {
        close(f * x, *y, REL, &format!("{what}: boundaries row {k}"));
    }
    // the traced curves: the same points (the tracer runs on the unit bodies, which
    // both families share), r × f
    let (x, y) = (
        floats(&t(one, "curves"), "r"),
        floats(&t(two, "curves"), "r"),
    );
    assert_eq!(x.len(), y.len(), "{what}: curve points");
    for (k, (x, y)) in x.iter().zip(&y).enumerate() {
        cmp(f * x, *y, &format!("{what}: curve point {k} r"));
    }
    assert_eq!(
        strings(&t(one, "curves"), "mode"),
        strings(&t(two, "curves"), "mode"),
        "{what}: curve modes"
    );
    let (x, y) = (atlas_events(one), atlas_events(two));
    assert_eq!(x.len(), y.len(), "{what}: events: {x:?} vs {y:?}");
    for (a, b) in x.iter().zip(&y) {
        assert_eq!(a.0, b.0, "{what}: events");
        cmp(a.1, b.1, &format!("{what}: {} p", a.0));
        if a.2.is_finite() || b.2.is_finite() {
            cmp(f * a.2, b.2, &format!("{what}: {} r", a.0));
        }
    }
}

/// `atlas` on a small grid and a density family with traced curves: densities × 2 scale
/// every boundary's `r` by 2 to `REL`, every curve point's and every codimension-2
/// event's bitwise (the tracer runs on the unit bodies, bitwise the same), the classes
/// and zone counts stay. Fails
/// with the tracer on the physical bodies (1642 against 1646 curve points, events only
/// to 1e-6: the step control sees the Floquet evaluations' rounding, which is not
/// covariant under scaling).
#[test]
fn metamorphic_atlas_density() {
    let d = TempDir::new("meta-atlas");
    let one = atlas(d.path(), "one", 1.0, 1.0);
    let two = atlas(d.path(), "two", 1.0, 2.0);
    same_atlas(&one, &two, 2.0, true, "density 2");
}

/// The same atlas with the semi-axes × 2: every `r` × 8, to `REL` (the unit bodies are
/// the same up to rounding), with the same curve points. Fails with the tracer on the
/// physical bodies (the curves' point counts differ).
#[test]
fn metamorphic_atlas_size() {
    let d = TempDir::new("meta-atlas-size");
    let one = atlas(d.path(), "one", 1.0, 1.0);
    let two = atlas(d.path(), "two", 2.0, 1.0);
    same_atlas(&one, &two, 8.0, false, "size 2");
}

// ---------------------------------------------------------------- orbits

fn orbits(dir: &Path, tag: &str, spec: &str) -> std::path::PathBuf {
    let s = format!("{tag}.toml");
    std::fs::write(dir.join(&s), spec).unwrap();
    let out = dir.join(format!("orb-{tag}"));
    ok(
        dir,
        &["orbits", &s, "--out", out.to_str().unwrap(), "--no-plot"],
    );
    out
}

/// The events of an `orbit-events.parquet` as `(family without @r, kind, planar_mode, r,
/// period, pair_sum)`.
type EventRows = Vec<(String, String, String, f64, f64, f64)>;

fn events(path: &Path) -> EventRows {
    let fam = strings(path, "family");
    let kind = strings(path, "kind");
    let met = strings(path, "planar_mode");
    let (r, t, s) = (
        floats(path, "r"),
        floats(path, "period"),
        floats(path, "pair_sum"),
    );
    (0..fam.len())
        .map(|k| {
            let f = fam[k].split('@').next().unwrap().to_string();
            (f, kind[k].clone(), met[k].clone(), r[k], t[k], s[k])
        })
        .collect()
}

#[track_caller]
fn same_events(base: &EventRows, other: &EventRows, fr: f64, ft: f64, what: &str) {
    let show = |e: &EventRows| {
        e.iter()
            .map(|x| format!("{} {} {} {}", x.0, x.1, x.2, x.3))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(
        base.len(),
        other.len(),
        "{what}: events\n{}\n--\n{}",
        show(base),
        show(other)
    );
    for (x, y) in base.iter().zip(other) {
        assert_eq!((&x.0, &x.1, &x.2), (&y.0, &y.1, &y.2), "{what}");
        close(fr * x.3, y.3, REL, &format!("{what}: {} {} r", x.0, x.1));
        close(
            ft * x.4,
            y.4,
            REL,
            &format!("{what}: {} {} period", x.0, x.1),
        );
        // the pair sum ℓ + 1/ℓ is 2 (branch point) or −2 (period doubling) at an event:
        // compared to the scale of 2
        if x.5.is_finite() {
            assert!(
                (x.5 - y.5).abs() <= REL * x.5.abs().max(2.0),
                "{what}: pair sum"
            );
        }
    }
}

/// `orbits` (every branch switch of the zone diagram) on the paper's body and with the
/// densities × 2: the same families and events, every `r` × 2 and every period (at
/// `E = 1`) × √2. Fails with switched families capped at an absolute `r ≤ 10` (at
/// densities × 2 the bridge from `T_c` to `F_bc` ends at `r ≈ 13.8`).
#[test]
fn metamorphic_orbits_density() {
    let d = TempDir::new("meta-orbits");
    let (a, b, c) = PAPER;
    let one = events(
        &orbits(d.path(), "one", &zones_spec(a, b, c, 1.0, 1.0)).join("orbit-events.parquet"),
    );
    let two = events(
        &orbits(d.path(), "two", &zones_spec(a, b, c, 2.0, 1.0)).join("orbit-events.parquet"),
    );
    same_events(&one, &two, 2.0, 2f64.sqrt(), "density 2");
}

/// `orbits` on the paper's body and on it with its semi-axes × 2: the same tree, every
/// `r` × 8 (`M ∝ k³`) and every period at `E = 1` × `2^{5/2}` (`I ∝ k⁵`, times as
/// `√I` at fixed energy), to 1e-9.
#[test]
fn metamorphic_orbits_size() {
    let d = TempDir::new("meta-orbits-size");
    let (a, b, c) = PAPER;
    let one = events(
        &orbits(d.path(), "one", &zones_spec(a, b, c, 1.0, 1.0)).join("orbit-events.parquet"),
    );
    let two = events(
        &orbits(
            d.path(),
            "two",
            &zones_spec(2.0 * a, 2.0 * b, 2.0 * c, 1.0, 1.0),
        )
        .join("orbit-events.parquet"),
    );
    same_events(&one, &two, 8.0, 2f64.powf(2.5), "size 2");
}

fn cont(dir: &Path, args: &[&str], b: &[String]) -> Value {
    json(dir, &with(&[&["orbit", "continue"], args].concat(), b))
}

/// `(kind, planar_mode, r, period)` of a family's events and its stop, from the JSON of
/// `orbit continue`.
fn family_events(v: &Value) -> Vec<(String, String, f64, f64)> {
    let f = &v["families"][0];
    assert_eq!(f["status"], "ok", "{f}");
    let mut out: Vec<_> = f["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["kind"].as_str().unwrap().to_string(),
                e["planar_mode"].as_str().unwrap_or("").to_string(),
                num(&e["r"]),
                num(&e["period"]),
            )
        })
        .collect();
    out.push((
        "stop".into(),
        f["stop"].as_str().unwrap().into(),
        num(&f["r_range"][1]),
        0.0,
    ));
    out
}

#[track_caller]
fn same_family(
    x: &Value,
    y: &Value,
    fr: f64,
    ft: f64,
    rename: &dyn Fn(&str) -> String,
    what: &str,
) {
    let (a, b) = (family_events(x), family_events(y));
    assert_eq!(a.len(), b.len(), "{what}: {a:?} vs {b:?}");
    for (p, q) in a.iter().zip(&b) {
        assert_eq!(
            (p.0.clone(), rename(&p.1)),
            (q.0.clone(), q.1.clone()),
            "{what}"
        );
        close(fr * p.2, q.2, REL, &format!("{what}: {} r", p.0));
        close(ft * p.3, q.3, REL, &format!("{what}: {} period", p.0));
    }
    assert_eq!(
        x["families"][0]["points"], y["families"][0]["points"],
        "{what}: the same steps"
    );
}

/// `orbit continue` from `T_c`'s boundary at `r = 2.2705` (the zone-2 family): densities
/// × 2 and × 0.5, size × 2 and relabelled axes give the same family, `r` scaled by `s`,
/// `k³`, periods (at `E = 1`) by `√s`, `k^{5/2}`. Fails with the `--r-max` default of an
/// absolute 10 (at densities × 2 the family's end is at `r = 4.72`, but its arclength
/// steps were absolute too).
#[test]
fn metamorphic_orbit_continue_density_size_and_relabelling() {
    let d = TempDir::new("meta-cont");
    let (a, b, c) = PAPER;
    let rb = 2.2705;
    let run = |mode: &str, f: f64, bd: &[String]| {
        let r = format!("{:e}", f * rb);
        cont(d.path(), &["--from-mode", mode, "--at-boundary", &r], bd)
    };
    let base = run("T_c", 1.0, &body(a, b, c, 1.0));
    let id = |m: &str| m.to_string();
    for s in [2.0, 0.5] {
        let v = run("T_c", s, &body(a, b, c, s));
        same_family(&base, &v, s, s.sqrt(), &id, &format!("density {s}"));
    }
    let v = run("T_c", 8.0, &body(2.0 * a, 2.0 * b, 2.0 * c, 1.0));
    same_family(&base, &v, 8.0, 2f64.powf(2.5), &id, "size 2");
    let v = run(&relabel("T_c"), 1.0, &body(b, c, a, 1.0));
    same_family(&base, &v, 1.0, 1.0, &|m| relabel(m), "relabelled");
}

/// `orbit continue` from a guess (the zone-7 caption orbit, continued up): densities × 2
/// at the same energy scale the guess and the section by `√2`; the family is the same
/// with `r × 2`, periods × `√2`.
#[test]
fn metamorphic_orbit_continue_from_a_guess_density() {
    let d = TempDir::new("meta-guess");
    let (a, b, c) = PAPER;
    // Fig. zone7fol's caption orbit (crates/floquet/src/orbit/tests_continuation.rs)
    let (p, l) = ([-11.4025, -11.4025, -13.6511], [-2.6, 2.6, 0.0]);
    let run = |f: f64, bd: &[String]| {
        let (ps, ls) = (triple(p.map(|v| v * f)), triple(l.map(|v| v * f)));
        let sec = format!("p_c={:e}", -13.6511 * f);
        cont(
            d.path(),
            &[
                "--p",
                &ps,
                "--l",
                &ls,
                "--section",
                &sec,
                "--towards",
                "up",
                "--max-points",
                "60",
            ],
            bd,
        )
    };
    let base = run(1.0, &body(a, b, c, 1.0));
    let v = run(2f64.sqrt(), &body(a, b, c, 2.0));
    same_family(&base, &v, 2.0, 2f64.sqrt(), &|m| m.to_string(), "density 2");
}

// ---------------------------------------------------------------- trajectory

fn trajectory(
    dir: &Path,
    tag: &str,
    p: [f64; 3],
    l: [f64; 3],
    t_end: f64,
    b: &[String],
) -> std::path::PathBuf {
    let out = dir.join(format!("traj-{tag}.parquet"));
    let (ps, ls, t) = (triple(p), triple(l), format!("{t_end:e}"));
    ok(
        dir,
        &with(
            &[
                "trajectory",
                "--p",
                &ps,
                "--l",
                &ls,
                "--t-end",
                &t,
                "--samples",
                "201",
                "--out",
                out.to_str().unwrap(),
            ],
            b,
        ),
    );
    out
}

/// A trajectory's columns `t, p_a … l_c`.
fn series(path: &Path) -> Vec<Vec<f64>> {
    ["t", "p_a", "p_b", "p_c", "l_a", "l_b", "l_c"]
        .iter()
        .map(|c| floats(path, c))
        .collect()
}

/// `trajectory` (a regular orbit near `T_c`, 60 time units): densities × 2 and × 0.5 at
/// the same `(P, L)` give the same states at times × s, size × 2 with `L × 2` at times
/// × 16, `(P, L) × 2` at times / 2, relabelled axes (states permuted) and a swap of two
/// axes (`L` reversed) the same states, to 1e-9 (not bitwise: with `atol = rtol` the
/// integrator's error control is not covariant under scaling; measured 2e-12 at × 2).
#[test]
fn metamorphic_trajectory_density_size_energy_and_relabelling() {
    let d = TempDir::new("meta-traj");
    let (a, b, c) = PAPER;
    let (p, l) = ([1.3, 0.2, 0.05], [0.01, 0.03, 0.8]);
    let t_end = 60.0;
    let base = series(&trajectory(
        d.path(),
        "base",
        p,
        l,
        t_end,
        &body(a, b, c, 1.0),
    ));
    let cmp =
        |v: &[Vec<f64>], ft: f64, fs: [f64; 6], perm: [usize; 6], bitwise: bool, what: &str| {
            for k in 0..base[0].len() {
                let (t0, t1) = (ft * base[0][k], v[0][k]);
                if bitwise {
                    assert_eq!(t0, t1, "{what}: t");
                } else {
                    close(t0, t1, REL, &format!("{what}: t"));
                }
                for n in 0..6 {
                    let (x, y) = (fs[n] * base[1 + n][k], v[1 + perm[n]][k]);
                    if bitwise {
                        assert_eq!(x, y, "{what}: sample {k} component {n}");
                    } else {
                        // components that cross zero compared at the scale of the state
                        let scale = base[1..].iter().map(|c| c[k].abs()).fold(0.0, f64::max);
                        assert!(
                            (x - y).abs() <= REL * scale * fs[n].abs().max(1.0),
                            "{what}: sample {k} component {n}: {x} vs {y}"
                        );
                    }
                }
            }
        };
    let ident = [0, 1, 2, 3, 4, 5];
    for s in [2.0, 0.5] {
        let v = series(&trajectory(
            d.path(),
            &format!("rho{s}"),
            p,
            l,
            s * t_end,
            &body(a, b, c, s),
        ));
        cmp(&v, s, [1.0; 6], ident, false, &format!("density {s}"));
    }
    let v = series(&trajectory(
        d.path(),
        "size",
        p,
        l.map(|x| 2.0 * x),
        16.0 * t_end,
        &body(2.0 * a, 2.0 * b, 2.0 * c, 1.0),
    ));
    cmp(
        &v,
        16.0,
        [1.0, 1.0, 1.0, 2.0, 2.0, 2.0],
        ident,
        false,
        "size 2",
    );
    let v = series(&trajectory(
        d.path(),
        "energy",
        p.map(|x| 2.0 * x),
        l.map(|x| 2.0 * x),
        t_end / 2.0,
        &body(a, b, c, 1.0),
    ));
    cmp(&v, 0.5, [2.0; 6], ident, false, "energy 4");
    let v = series(&trajectory(
        d.path(),
        "relabel",
        relabel_state(p),
        relabel_state(l),
        t_end,
        &body(b, c, a, 1.0),
    ));
    // old component a (0) is new c (2), b → a, c → b
    cmp(&v, 1.0, [1.0; 6], [2, 0, 1, 5, 3, 4], false, "relabelled");
    // a swap of a and b is a reflection: L changes sign
    let sw = |x: [f64; 3]| [x[1], x[0], x[2]];
    let v = series(&trajectory(
        d.path(),
        "swap",
        sw(p),
        sw(l).map(|x| -x),
        t_end,
        &body(b, a, c, 1.0),
    ));
    cmp(
        &v,
        1.0,
        [1.0, 1.0, 1.0, -1.0, -1.0, -1.0],
        [1, 0, 2, 4, 3, 5],
        false,
        "a ↔ b",
    );
}

// ---------------------------------------------------------------- lyapunov

fn lyapunov(dir: &Path, p: [f64; 3], l: [f64; 3], t_end: f64, dt: f64, b: &[String]) -> f64 {
    let (ps, ls, t, i) = (
        triple(p),
        triple(l),
        format!("{t_end:e}"),
        format!("{dt:e}"),
    );
    let v = json(
        dir,
        &with(
            &[
                "lyapunov",
                "--p",
                &ps,
                "--l",
                &ls,
                "--t-end",
                &t,
                "--interval",
                &i,
                "--rtol",
                "1e-12",
                "--json",
            ],
            b,
        ),
    );
    num(&v["lambda_max"])
}

/// `lyapunov` (the largest exponent, 1/time): densities × s with the run and interval ×
/// s divide it by `s`, `(P, L) × 2` multiplies it by 2 (to 1e-9 over a short run;
/// measured 1.4e-14 at densities × 2). Size scaling and relabelling: see
/// `metamorphic_lyapunov_size_and_relabelling`.
#[test]
fn metamorphic_lyapunov_density_and_energy() {
    let d = TempDir::new("meta-lyap");
    let (a, b, c) = PAPER;
    let (p, l) = ([1.3, 0.2, 0.05], [0.01, 0.03, 0.8]);
    let (t_end, dt) = (40.0, 1.0);
    let base = lyapunov(d.path(), p, l, t_end, dt, &body(a, b, c, 1.0));
    for s in [2.0, 0.5] {
        let v = lyapunov(d.path(), p, l, s * t_end, s * dt, &body(a, b, c, s));
        close(v, base / s, REL, &format!("density {s}"));
    }
    let v = lyapunov(
        d.path(),
        p.map(|x| 2.0 * x),
        l.map(|x| 2.0 * x),
        t_end / 2.0,
        dt / 2.0,
        &body(a, b, c, 1.0),
    );
    close(v, 2.0 * base, REL, "energy 4");
}

/// Issue 28's body (`a, b, c = 1, 0.9, 0.8`, `ρs = 2`, `ρf = 1`), whose branch points all
/// lie above the old absolute cap `r = 10`: the whole tree of `orbits` at these
/// densities and at half of both: the same families and events, every `r` halved and
/// every period (at `E = 1`) × √½, to 1e-9. Every family reaches its end (a planar mode,
/// its own range, or the homoclinic limit at `2M_a` that the two families from `F_ac`
/// approach with the period growing without bound): none stops at a limit.
#[test]
fn metamorphic_orbit_tree_of_an_untuned_body_at_half_the_densities() {
    let d = TempDir::new("meta-tree");
    let spec = |rs: f64, rf: f64| {
        format!(
            "name = \"tree\"\nenergy = 1.0\nmodes = \"all\"\n[body]\na = 1.0\nb = 0.9\n\
             c = 0.8\nrho_s = {rs:e}\nrho_f = {rf:e}\n[ratio]\nexistence = 120\n\
             end_points = 120\nend_min = 1e-10\n"
        )
    };
    let full = orbits(d.path(), "full", &spec(2.0, 1.0));
    let half = orbits(d.path(), "half", &spec(1.0, 0.5));
    let one = events(&full.join("orbit-events.parquet"));
    let two = events(&half.join("orbit-events.parquet"));
    same_events(&one, &two, 0.5, 0.5f64.sqrt(), "densities × ½");
    let ev = full.join("orbit-events.parquet");
    let (kind, detail, fam) = (
        strings(&ev, "kind"),
        column(&ev, "detail"),
        strings(&ev, "family"),
    );
    let detail: Vec<Option<String>> = detail
        .iter()
        .flat_map(|a| {
            let s = a.as_string::<i32>();
            (0..s.len())
                .map(|i| s.is_valid(i).then(|| s.value(i).to_string()))
                .collect::<Vec<_>>()
        })
        .collect();
    let mut homoclinic = 0;
    let mut switched = 0;
    for k in 0..kind.len() {
        if kind[k] != "stop" {
            continue;
        }
        let why = detail[k].clone().unwrap_or_default();
        let planar = !fam[k].contains('/');
        let depth = fam[k].matches('/').count();
        switched += usize::from(!planar);
        // families below the branch point at 14.6958 of the F_ac family (depth 2 and
        // more) run into a period-doubling region and stop at max_points: a limit,
        // warned about; every other family reaches its end
        assert!(
            why.starts_with("met the planar mode")
                || why.starts_with("homoclinic")
                || (planar && why.starts_with("r left"))
                || (depth >= 2 && why.starts_with("max_points")),
            "{}: {why}",
            fam[k]
        );
        if why.starts_with("homoclinic") {
            assert!(why.contains("2M_a = 14.53123293"), "{why}");
            homoclinic += 1;
        }
    }
    // the two families from F_ac at depth 1 are homoclinic (at 2M_a)
    assert!(switched >= 8, "{switched} switched families");
    assert!(homoclinic >= 2, "{homoclinic} homoclinic");
}

/// `lyapunov` under size × 2 (`L × 2`, the run and interval × 16: `λ / 16`), a cyclic
/// relabelling of the axes (states permuted) and a swap of two (`L` reversed): the same
/// exponent to 1e-9. Fails with the tangent vector starting along a fixed direction in
/// Euclidean coordinates (`crates/dynamics/src/trajectory/lyapunov.rs`), which size
/// scaling (`δL → kδL`, not `δP`) and a permutation of the axes move: then only the limit
/// `t → ∞` is invariant.
#[test]
fn metamorphic_lyapunov_size_and_relabelling() {
    let d = TempDir::new("meta-lyap-size");
    let (a, b, c) = PAPER;
    let (p, l) = ([1.3, 0.2, 0.05], [0.01, 0.03, 0.8]);
    let (t_end, dt) = (40.0, 1.0);
    let base = lyapunov(d.path(), p, l, t_end, dt, &body(a, b, c, 1.0));
    let v = lyapunov(
        d.path(),
        p,
        l.map(|x| 2.0 * x),
        16.0 * t_end,
        16.0 * dt,
        &body(2.0 * a, 2.0 * b, 2.0 * c, 1.0),
    );
    close(v, base / 16.0, REL, "size 2");
    let v = lyapunov(
        d.path(),
        relabel_state(p),
        relabel_state(l),
        t_end,
        dt,
        &body(b, c, a, 1.0),
    );
    close(v, base, REL, "relabelled");
    let sw = |x: [f64; 3]| [x[1], x[0], x[2]];
    let v = lyapunov(
        d.path(),
        sw(p),
        sw(l).map(|x| -x),
        t_end,
        dt,
        &body(b, a, c, 1.0),
    );
    close(v, base, REL, "a <-> b");
}
