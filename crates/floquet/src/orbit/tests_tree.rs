//! Tests of the periodic-orbit tree: switched families start at their parent's event and
//! leave it continuously (the first corrected point tends to the event as the step
//! shrinks), and the period-doubling cascade of the paper's body follows the universal
//! scaling of area-preserving maps.

use super::*;
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;

/// The continuation of `orbit_diagram` (its defaults) with `r` limited to `[lo, hi]`.
fn window(lo: f64, hi: f64, max_points: usize) -> ContinuationOptions {
    ContinuationOptions {
        r_min: lo,
        r_max: hi,
        max_points,
        ..DiagramOptions::default().continuation
    }
}

/// The first event of `kind` of `fam` within `tol` of `r`.
fn event_near(fam: &OrbitFamily, kind: EventKind, r: f64, tol: f64) -> FamilyEvent {
    fam.events
        .iter()
        .find(|e| e.kind == kind && (e.point.r - r).abs() <= tol)
        .cloned()
        .unwrap_or_else(|| {
            panic!(
                "no {} near r = {r}: {:?}",
                kind.as_str(),
                fam.events
                    .iter()
                    .map(|e| (e.kind.as_str(), e.point.r))
                    .collect::<Vec<_>>()
            )
        })
}

/// Families of the paper body's tree and next to it (the names of `kirchhoff orbits`:
/// `T_c/branch_point@4.7058820959` is `P`), and the events they were switched at.
struct Chain {
    body: Body,
    /// `P`, the family from `T_c`'s branch point at `r = 4.7058820959`.
    p: OrbitFamily,
    /// `P`'s branch point at `4.8794858207`, where the corrector fails next to it.
    a_event: FamilyEvent,
    /// `P`'s branch point at `5.0760604248`.
    b_event: FamilyEvent,
    /// `P`'s point at `r = 4.8837609392`, off its branch points, as an "event": what the
    /// location returned for `a_event` before the bisection around the corrector's
    /// failures (Brent's steps failed, and the end of the step was taken).
    off: FamilyEvent,
    /// The cascade's period doublings: the first of the family `X` that a switch at
    /// `off` lands on, then each doubled family's first.
    doublings: Vec<(OrbitFamily, FamilyEvent)>,
}

fn chain() -> Chain {
    let body = Body::paper();
    let tc = Mode::parse("T_c", &body).unwrap();
    let segs = DiagramOptions::default().segments;
    let scan = scan_planar(&body, tc, 4.69, 4.72, segs, &window(0.0, 8.0, 400)).unwrap();
    let e0 = event_near(&scan, EventKind::BranchPoint, 4.7058820959, 1e-6);
    let o = window(0.0, 5.1, 400);
    let p = continue_family(
        &body,
        &FamilyStart::switch(&body, &scan, &e0, 1.0, &o).unwrap(),
        &o,
    )
    .unwrap();
    let a_event = event_near(&p, EventKind::BranchPoint, 4.8794858207, 1e-6);
    let b_event = event_near(&p, EventKind::BranchPoint, 5.0760604248, 1e-6);
    let at = p
        .points
        .iter()
        .position(|q| (q.r - 4.8837609392).abs() <= 1e-6)
        .expect("P's point at 4.8838");
    let off = FamilyEvent {
        kind: EventKind::BranchPoint,
        point: p.points[at].clone(),
        after: at,
        bracket: 0.0,
        met: None,
    };
    let o = window(0.0, 4.96, 400);
    let mut parent = continue_family(
        &body,
        &FamilyStart::switch(&body, &p, &off, 1.0, &o).unwrap(),
        &o,
    )
    .unwrap();
    // the doublings of the cascade: 4.9397…, 4.9457…, 4.94645…, 4.94653… (each the
    // first period doubling of the previous family above its start)
    let mut doublings = Vec::new();
    for _ in 0..4 {
        let start = parent.points[0].r;
        let e = parent
            .events
            .iter()
            .find(|e| e.kind == EventKind::PeriodDoubling && e.point.r > start)
            .cloned()
            .expect("a period doubling above the start");
        let next = continue_family(
            &body,
            &FamilyStart::switch(&body, &parent, &e, 1.0, &o).unwrap(),
            &o,
        )
        .unwrap();
        doublings.push((parent, e));
        parent = next;
    }
    Chain {
        body,
        p,
        a_event,
        b_event,
        off,
        doublings,
    }
}

/// `P`'s branch point at `4.8794858207` is located (`ℓ + 1/ℓ = 2` within [`LOCATED`]):
/// next to it the corrector fails (more than 8 iterations as the bordered matrix becomes
/// singular) and Brent's steps came close enough to fail, so the location returned the
/// end of the step (`r = 4.8838`, `ℓ + 1/ℓ = 2.113`); a bisection around the failures
/// locates it. A switch from that point off the branch point does not start on a branch
/// through it: its first step lands `0.022` away for any step from `0.02` down to
/// `0.0025` (on the family `X` through `r = 4.8795`): the tree switches at located events
/// only and refuses a first step that jumps (`‖z₁ − z₀‖ > 1.25Δs`).
#[test]
fn regress_a_branch_point_where_the_corrector_fails_next_to_it_is_located() {
    let c = chain();
    let test = c.a_event.point.multipliers.pair_sum - 2.0;
    assert!(test.abs() <= LOCATED, "{test} at r = {}", c.a_event.point.r);
    for ds in [0.02, 0.005, 0.0025] {
        let o = ContinuationOptions {
            ds,
            ..window(0.0, 8.0, 2)
        };
        let f = continue_family(
            &c.body,
            &FamilyStart::switch(&c.body, &c.p, &c.off, 1.0, &o).unwrap(),
            &o,
        )
        .unwrap();
        let (p0, p1) = (&f.points[0], &f.points[1]);
        let dz =
            p0.z.iter()
                .zip(&p1.z)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
        assert!(dz > 1.25 * ds, "ds {ds}: |dz| {dz}");
        assert!((p1.r - 4.8794858205).abs() < 1e-3, "{}", p1.r);
    }
}

/// The period-doubling cascade of the paper's body converges geometrically with the
/// ratio of area-preserving maps, δ = 8.7210972 (Greene, MacKay, Vivaldi & Feigenbaum,
/// Physica D 3 (1981) 468: the Kirchhoff equations at fixed Casimirs and energy are a
/// two-degree-of-freedom Hamiltonian system, whose return maps preserve area): an
/// independent check that period-doubled orbits are switched to and their doublings
/// located correctly. (The cascade is on the family `X` that a switch from `P`'s point
/// at `4.8838` lands on, a family of converged orbits near `P`'s branch point at
/// `4.8795` that the tree does not reach: see `Chain`.) Measured: δ₁ = 8.54, δ₂ = 8.738 (0.2 % from the limit; the
/// ratios approach it as `δ − δₙ ∝ δ⁻ⁿ`): δ₂ within 1 %.
/// And each doubled family starts at twice its parent's period at the doubling.
#[test]
fn analytic_the_period_doubling_cascade_scales_like_area_preserving_maps() {
    let c = chain();
    let r: Vec<f64> = c.doublings.iter().map(|(_, e)| e.point.r).collect();
    eprintln!("cascade: {r:?}");
    for w in r.windows(2) {
        assert!(w[1] > w[0], "the cascade accumulates from below: {r:?}");
    }
    let delta: Vec<f64> = r
        .windows(3)
        .map(|w| (w[1] - w[0]) / (w[2] - w[1]))
        .collect();
    eprintln!("delta: {delta:?}");
    const AREA_PRESERVING_DELTA: f64 = 8.7210972;
    let last = *delta.last().unwrap();
    assert!(
        (last - AREA_PRESERVING_DELTA).abs() <= 0.01 * AREA_PRESERVING_DELTA,
        "δ = {delta:?}"
    );
    // the multiplier at each doubling is −1 (pair sum −2) to the location's accuracy
    for (fam, e) in &c.doublings {
        assert!(
            (e.point.multipliers.pair_sum + 2.0).abs() <= 1e-6,
            "{}",
            e.point.multipliers.pair_sum
        );
        let o = window(0.0, 4.96, 3);
        let d = continue_family(
            &c.body,
            &FamilyStart::switch(&c.body, fam, e, 1.0, &o).unwrap(),
            &o,
        )
        .unwrap();
        let t0 = d.points[0].period;
        assert!(
            (t0 - 2.0 * e.point.period).abs() <= 1e-9 * t0,
            "{t0} vs 2 × {}",
            e.point.period
        );
        assert_eq!(d.points[0].r, e.point.r);
    }
}

/// A switched family leaves its parent's event continuously: its first corrected point
/// tends to the event as the first step shrinks (at a branch point and at a period
/// doubling: halving the step at least about halves the distance in `(r, period)`).
#[test]
fn invariant_switched_families_leave_the_event_continuously() {
    let c = chain();
    let (d_parent, d_event) = &c.doublings[0];
    for (parent, event, what) in [
        (&c.p, &c.b_event, "branch point"),
        (d_parent, d_event, "period doubling"),
    ] {
        let mut dist = Vec::new();
        for ds in [0.02, 0.01, 0.005, 0.0025] {
            let o = ContinuationOptions {
                ds,
                ds_min: ds.min(1e-7),
                ..window(0.0, 8.0, 2)
            };
            let f = continue_family(
                &c.body,
                &FamilyStart::switch(&c.body, parent, event, 1.0, &o).unwrap(),
                &o,
            )
            .unwrap();
            let (p0, p1) = (&f.points[0], &f.points[1]);
            dist.push((p1.r - p0.r).abs() + (p1.period - p0.period).abs() / p0.period);
        }
        eprintln!("{what}: distances {dist:?}");
        for w in dist.windows(2) {
            assert!(w[1] <= 0.75 * w[0], "{what}: {dist:?}");
        }
        assert!(dist[3] <= 0.01, "{what}: {dist:?}");
    }
}

/// The paper body's tree: every switched family starts at its parent's event (the same
/// `r`; the same period at a branch point, twice it at a period doubling), every event
/// of every family is switched at or listed with why not, and no family fails. The
/// tree (measured): the 6 planar modes, their 4 bridges, and, switched at the branch
/// point `4.8795` of the bridge `P` from `T_c` at `4.7059` to `F_bc` at `6.9066`, another
/// family `H` joining the same two pitchforks (both directions), which crosses `P` again
/// at `5.0761`: 12 families.
#[test]
fn invariant_every_switched_family_starts_at_its_parents_event() {
    let body = Body::paper();
    let d = orbit_diagram(&body, &DiagramOptions::default()).unwrap();
    let names: Vec<&str> = d.iter().map(|f| f.name.as_str()).collect();
    eprintln!("{names:#?}");
    assert_eq!(d.len(), 12, "{names:?}");
    for f in &d {
        let fam = f
            .result
            .as_ref()
            .unwrap_or_else(|e| panic!("{}: {e}", f.name));
        for (i, e) in fam.events.iter().enumerate() {
            if e.kind == EventKind::Fold {
                continue;
            }
            let kids = d
                .iter()
                .filter(|g| {
                    g.parent.as_deref() == Some(f.name.as_str()) && g.switched_at == Some(i)
                })
                .count();
            let listed = f.not_switched.iter().any(|(k, _)| *k == i);
            assert!(
                (kids > 0) != listed,
                "{} event {i} at r = {}: {kids} children, listed {listed}",
                f.name,
                e.point.r
            );
        }
        let Some(parent) = &f.parent else { continue };
        let p = d.iter().find(|g| &g.name == parent).unwrap();
        let e = &p.result.as_ref().unwrap().events[f.switched_at.unwrap()];
        let first = &fam.points[0];
        assert_eq!(first.r, e.point.r, "{}", f.name);
        let factor = if e.kind == EventKind::PeriodDoubling {
            2.0
        } else {
            1.0
        };
        assert!(
            (first.period - factor * e.point.period).abs() <= 1e-12 * first.period,
            "{}: {} vs {factor} × {}",
            f.name,
            first.period,
            e.point.period
        );
        assert_eq!(f.depth, p.depth + 1);
    }
}
