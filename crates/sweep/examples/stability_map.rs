//! A stability map over `r = P·P/E` for one mode of the paper's body, built from plain
//! Rust values (no TOML), evaluated on all cores and written to Parquet.
//!
//! ```sh
//! cargo run --release -p kirchhoff-sweep --example stability_map -- /tmp/t_c.parquet
//! ```

use kirchhoff_floquet::Stability;
use kirchhoff_sweep::Silent;
use kirchhoff_sweep::evaluate::{RowStatus, evaluate_all};
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::provenance::base_metadata;
use kirchhoff_sweep::schema::rows_table;
use kirchhoff_sweep::spec::{Modes, RatioSpec, Spec};
use kirchhoff_sweep::table::write_parquet;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "t_c.parquet".into());
    // T_c over its existence range (0, 2 M_a): 200 interior points and 50 log-spaced
    // points near each end, on the paper's body (the default [body])
    let spec = Spec {
        modes: Modes::List(vec!["T_c".into()]),
        ratio: RatioSpec {
            existence: Some(200),
            end_points: Some(50),
            ..RatioSpec::default()
        },
        ..Spec::default()
    };
    let plan = Plan::new(&spec, None)?;
    let rows = evaluate_all(&plan, &plan.points(), plan.rtol, "sweep", &Silent);
    let unstable = rows
        .iter()
        .filter(|r| r.status == RowStatus::Ok && r.stability != Some(Stability::Stable))
        .count();
    let n = write_parquet(out.as_ref(), &rows_table(&rows), &base_metadata())?;
    println!("{n} points of T_c, {unstable} unstable, written to {out}");
    Ok(())
}
