//! The outputs of an ensemble that `kirchhoff ensemble` and `kirchhoff merge` (of a
//! sharded ensemble run) share: the overlay of the members in `L` space, and the merge.

use crate::plot::render;
use crate::progress::Bar;
use crate::usage;
use anyhow::Result;
use kirchhoff_figures::plot_trajectory::EnsembleFigure;
use kirchhoff_sweep::ensemble::parse_spec;
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::provenance::base_metadata;
use kirchhoff_sweep::shard::RunStatus;

/// The overlay of the members in `L` space.
pub fn figure(
    name: &str,
    ok: usize,
    t_end: f64,
    members: Vec<(String, Vec<[f64; 3]>)>,
) -> EnsembleFigure {
    EnsembleFigure {
        title: format!("{name}: {ok} trajectories in L space, t ≤ {t_end}"),
        members,
    }
}

/// `kirchhoff merge RUN` of a complete ensemble run: `NAME.parquet` (the shards' parts
/// in order, the provenance's `members` list joined) and the overlay `NAME.png`, as an
/// unsharded run writes them.
pub fn merge(run: &std::path::Path, st: &RunStatus, out: &std::path::Path) -> Result<()> {
    use kirchhoff_sweep::shard::{PART_FILE, merge_table, parquet_metadata, shard_dir};
    let name = st.info.tables[0].clone();
    let mut outputs = OutputPlan::new("merge");
    let h_table = outputs.file_in(out, &format!("{name}.parquet"), "--out")?;
    let h_plot = outputs.file_in(out, &format!("{name}.png"), "--out")?;
    let set = crate::args::open_outputs(outputs)?;
    // the members of every shard, in order (each part's provenance lists its own)
    let mut members = vec![];
    for i in 0..st.info.shards {
        let kv = parquet_metadata(&shard_dir(run, &name, i).join(PART_FILE))?;
        let list = kv.iter().find(|e| e.0 == "members").map(|e| e.1.as_str());
        match list.map(serde_json::from_str::<Vec<serde_json::Value>>) {
            Some(Ok(v)) => members.extend(v),
            _ => {
                return Err(usage(format!(
                    "RUN: shard {i}'s table has no readable list of members"
                )));
            }
        }
    }
    let mut meta: Vec<(String, String)> = base_metadata()
        .into_iter()
        .filter(|(k, _)| k == "created" || k == "command_line")
        .collect();
    meta.push(set.metadata());
    meta.push((
        "members".into(),
        serde_json::Value::Array(members).to_string(),
    ));
    let rows = merge_table(run, st, &name, set.staged(h_table), &meta, &Bar::new())
        .map_err(|e| set.write_error(h_table, e))?;
    let t_end = parse_spec(&run.join(kirchhoff_sweep::shard::RUN_FILE), &st.info.spec)?.t_end;
    let (ok, overlay) = kirchhoff_sweep::ensemble::read_overlay(set.staged(h_table))?;
    render(
        &set,
        h_plot,
        (1400, 1400),
        &figure(&name, ok, t_end, overlay),
    )?;
    crate::args::commit_outputs(set)?;
    println!(
        "merged {} shards: wrote {rows} rows ({} members) to {}",
        st.info.shards,
        st.info.points,
        out.join(format!("{name}.parquet")).display()
    );
    Ok(())
}
