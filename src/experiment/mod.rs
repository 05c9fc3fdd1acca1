//! The experiment runner: a TOML spec defines a sweep (scenes × resolutions × photons ×
//! iterations × backends × gather variants × partitioners × workgroup sizes × grid divisions
//! × α × seeds × repetitions, optionally in labelled groups); every run becomes a row of
//! DIR/results.csv, appended and flushed as it finishes; the directory then gets
//! results.json, charts (PNG and SVG) and report.md.
//!
//! A run that errors (e.g. the OpenCL backend on a machine without it) is a failed row
//! holding the error text; the sweep goes on. `resume` skips runs whose key is already in
//! results.csv; `shard` runs every N-th run; [`merge`] joins shards.

pub mod charts;
pub mod context;
pub mod plan;
pub mod predict;
mod protect;
pub mod report;
pub mod results;
pub mod run;
pub mod spec;
mod spec_check;
mod watchdog;

use crate::out_lock::OutDirLock;
use anyhow::Context as _;
use plan::PlannedRun;
use ppmlab_clustering::Registry;
use results::{Row, SnapshotRow};
use spec::Spec;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

/// How to run a spec.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Output directory.
    pub out: PathBuf,
    /// Skip runs already in results.csv.
    pub resume: bool,
    /// Re-run the failed rows of results.csv (with `resume`).
    pub retry_failed: bool,
    /// Use the spec's `[quick]` overrides.
    pub quick: bool,
    /// Run only runs i, i + n, i + 2n, … of the sweep.
    pub shard: Option<(usize, usize)>,
    /// Print a line per run.
    pub verbose: bool,
    /// Per-run wall-clock limit (s), over the spec's `run_timeout_s`.
    pub run_timeout_s: Option<f64>,
    /// Run only the runs of these groups (a label also selects its `label:…` sub-groups).
    pub groups: Option<Vec<String>>,
    /// Without `resume`: replace results.csv even when it holds runs this sweep would lose
    /// (another sweep's, or an unfinished run of this one).
    pub force: bool,
}

/// What a sweep did.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// Runs in the sweep (this shard).
    pub planned: usize,
    /// Runs skipped because results.csv had them.
    pub skipped: usize,
    /// Runs executed successfully.
    pub ok: usize,
    /// Runs that failed (recorded with their error).
    pub failed: usize,
    /// True when Ctrl-C stopped the sweep.
    pub interrupted: bool,
}

/// DIR/results.csv.
pub fn results_path(dir: &Path) -> PathBuf {
    dir.join("results.csv")
}
/// DIR/snapshots.csv.
pub fn snapshots_path(dir: &Path) -> PathBuf {
    dir.join("snapshots.csv")
}

/// Loads results.csv and snapshots.csv; a cut last line (interruption) is dropped and the
/// files rewritten clean, and snapshot rows without a finished run are dropped.
pub fn load_results(dir: &Path) -> anyhow::Result<(Vec<Row>, Vec<SnapshotRow>)> {
    let (rows, bad) = results::read_csv::<Row>(&results_path(dir))?;
    if bad > 0 {
        eprintln!(
            "warning: {}: dropped {bad} malformed row(s)",
            results_path(dir).display()
        );
        results::write_csv(&results_path(dir), &rows)?;
    }
    let (snaps, bad_s) = results::read_csv::<SnapshotRow>(&snapshots_path(dir))?;
    let keys: HashSet<&str> = rows.iter().map(|r| r.key.as_str()).collect();
    let kept: Vec<SnapshotRow> = snaps
        .iter()
        .filter(|s| keys.contains(s.key.as_str()))
        .cloned()
        .collect();
    if bad_s > 0 || kept.len() != snaps.len() {
        results::write_csv(&snapshots_path(dir), &kept)?;
    }
    Ok((rows, kept))
}

/// The runs of this shard.
pub fn shard_runs(all: Vec<PlannedRun>, shard: Option<(usize, usize)>) -> Vec<PlannedRun> {
    match shard {
        None => all,
        Some((i, n)) => all
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % n == i)
            .map(|(_, r)| r)
            .collect(),
    }
}

/// Runs a spec file into `opts.out`, then writes results.json, the charts and report.md.
pub fn run_spec(spec_path: &Path, opts: &Options, registry: &Registry) -> anyhow::Result<Summary> {
    let spec = Spec::load(spec_path)?;
    if let Some(t) = opts.run_timeout_s {
        if !(t > 0.0 && t.is_finite()) {
            anyhow::bail!("--run-timeout {t}: expected a positive, finite number of seconds");
        }
    }
    let all = plan::expand(&spec, opts.quick)?;
    for r in &all {
        if !registry.knows(&r.params.settings.partitioner) {
            anyhow::bail!(
                "{}: unknown partitioner '{}'; expected one of: {} (each also as NAME+packets)",
                spec_path.display(),
                r.params.settings.partitioner,
                registry.names().join(", ")
            );
        }
    }
    let all: Vec<PlannedRun> = match &opts.groups {
        None => all,
        Some(only) => {
            for l in only {
                if !all.iter().any(|r| {
                    r.groups
                        .iter()
                        .any(|g| g == l || g.starts_with(&format!("{l}:")))
                }) {
                    anyhow::bail!(
                        "--groups {l}: no group of {} is labelled so",
                        spec_path.display()
                    );
                }
            }
            all.into_iter()
                .filter(|r| {
                    r.groups.iter().any(|g| {
                        only.iter()
                            .any(|l| g == l || g.starts_with(&format!("{l}:")))
                    })
                })
                .collect()
        }
    };
    let runs = shard_runs(all, opts.shard);
    let dir = &opts.out;
    std::fs::create_dir_all(dir).with_context(|| {
        format!(
            "--out {}: cannot create the output directory",
            dir.display()
        )
    })?;
    let _lock = OutDirLock::acquire(dir, "--out")?;
    if let Some(w) = &_lock.warning {
        eprintln!("warning: {w}");
    }
    if !opts.resume {
        let planned: HashSet<String> = runs.iter().map(|r| r.params.key()).collect();
        protect::protect_results(dir, &planned, opts.force)?;
    }
    // The spec travels with the results, so `plot` and `merge` know the report kind.
    std::fs::write(dir.join("spec.toml"), std::fs::read_to_string(spec_path)?)?;
    let meta = serde_json::json!({ "spec": spec_path.display().to_string(), "quick": opts.quick, "shard": opts.shard.map(|(i, n)| format!("{i}/{n}")), "version": crate::stats::version_string() });
    std::fs::write(dir.join("sweep.json"), serde_json::to_string_pretty(&meta)?)?;
    let rp = results_path(dir);
    if !opts.resume {
        for p in [rp.clone(), snapshots_path(dir)] {
            if p.exists() {
                std::fs::remove_file(&p).with_context(|| {
                    format!(
                        "{}: cannot remove the previous results (use --resume to keep them)",
                        p.display()
                    )
                })?;
            }
        }
    }
    let (mut rows, _) = load_results(dir)?;
    // A results.csv written by an older version (other columns) is rewritten in this
    // version's columns before rows are appended (columns it lacks read as empty).
    let head = |p: &Path| {
        std::fs::read_to_string(p)
            .ok()
            .and_then(|t| t.lines().next().map(str::to_string))
            .unwrap_or_default()
    };
    if rp.exists() && !rows.is_empty() && head(&rp) != results::csv_header::<Row>().join(",") {
        results::write_csv(&rp, &rows)?;
    }
    let sp = snapshots_path(dir);
    if sp.exists() && head(&sp) != results::csv_header::<SnapshotRow>().join(",") {
        let (snaps, _) = results::read_csv::<SnapshotRow>(&sp)?;
        results::write_csv(&sp, &snaps)?;
    }
    if opts.retry_failed {
        let before = rows.len();
        rows.retain(|r| r.ok());
        if rows.len() != before {
            results::write_csv(&rp, &rows)?;
        }
    }
    let done: HashSet<String> = rows.iter().map(|r| r.key.clone()).collect();
    let mut sum = Summary {
        planned: runs.len(),
        ..Default::default()
    };
    let mut ctx = context::Context::new(dir, &spec.dir, registry);
    ctx.timeout_s = opts.run_timeout_s.or(spec.run_timeout_s);
    let todo: Vec<&PlannedRun> = runs
        .iter()
        .filter(|r| !done.contains(&r.params.key()))
        .collect();
    sum.skipped = runs.len() - todo.len();
    let t0 = std::time::Instant::now();
    for (i, r) in todo.iter().enumerate() {
        if crate::render::INTERRUPTED.load(Ordering::SeqCst) {
            sum.interrupted = true;
            break;
        }
        let out = run::execute(&mut ctx, r);
        if out.interrupted {
            sum.interrupted = true;
            eprintln!("interrupted: run {} not recorded", out.row.key);
            break;
        }
        // Snapshots first: a row in results.csv means its snapshots are complete.
        for s in &out.snapshots {
            results::append_csv(&snapshots_path(dir), s)?;
        }
        results::append_csv(&rp, &out.row)?;
        if out.row.ok() {
            sum.ok += 1;
        } else {
            sum.failed += 1;
        }
        if opts.verbose {
            let what = if out.row.ok() {
                format!(
                    "gather {:.2} ms, wall {:.2} s",
                    out.row.gather_ms.unwrap_or(0.0),
                    out.row.wall_s.unwrap_or(0.0)
                )
            } else {
                format!("FAILED: {}", out.row.error)
            };
            eprintln!(
                "[{}/{}] {:.0} s  {}  {}",
                i + 1,
                todo.len(),
                t0.elapsed().as_secs_f64(),
                out.row.key,
                what
            );
        }
    }
    write_outputs(dir)?;
    Ok(sum)
}

/// Writes results.json, the charts and report.md from DIR's CSVs (and DIR/spec.toml, when
/// present, for the report kind).
pub fn write_outputs(dir: &Path) -> anyhow::Result<()> {
    let (rows, snaps) = load_results(dir)?;
    let spec_file = dir.join("spec.toml");
    let spec = if spec_file.exists() {
        Spec::load(&spec_file)?
    } else {
        Spec {
            report: "generic".into(),
            ..Default::default()
        }
    };
    let quick = std::fs::read_to_string(dir.join("sweep.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["quick"].as_bool())
        .unwrap_or(false);
    let json = serde_json::json!({
        "version": crate::stats::version_string(),
        "spec": spec.name(),
        "report": spec.report,
        "rows": rows,
        "snapshots": snaps,
    });
    std::fs::write(
        dir.join("results.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    let charts = report::draw_charts(dir, &spec, &rows, &snaps, quick)?;
    let md = report::render(&spec, &rows, &snaps, &charts, quick);
    std::fs::write(dir.join("report.md"), md)?;
    Ok(())
}

/// Joins the results of several directories (shards) into `out`: rows deduplicated by key
/// (the first directory wins), the snapshots and GPU-model predictions of the kept rows,
/// reference images, the spec; then writes the outputs.
pub fn merge(out: &Path, dirs: &[PathBuf]) -> anyhow::Result<usize> {
    std::fs::create_dir_all(out).with_context(|| {
        format!(
            "--out {}: cannot create the output directory",
            out.display()
        )
    })?;
    let _lock = OutDirLock::acquire(out, "--out")?;
    if let Some(w) = &_lock.warning {
        eprintln!("warning: {w}");
    }
    protect::protect_merged(out, dirs)?;
    let mut rows: Vec<Row> = Vec::new();
    let mut snaps: Vec<SnapshotRow> = Vec::new();
    let mut preds = Vec::new();
    let mut seen = HashSet::new();
    for d in dirs {
        if !results_path(d).exists() {
            anyhow::bail!("{}: no results.csv to merge", d.display());
        }
        let (r, s) = load_results(d)?;
        let fresh: HashSet<String> = r
            .iter()
            .filter(|x| !seen.contains(&x.key))
            .map(|x| x.key.clone())
            .collect();
        rows.extend(r.into_iter().filter(|x| fresh.contains(&x.key)));
        snaps.extend(s.into_iter().filter(|x| fresh.contains(&x.key)));
        let p = predict::read_predictions(d);
        preds.extend(p.into_iter().filter(|x| fresh.contains(&x.key)));
        seen.extend(fresh);
        if !out.join("spec.toml").exists() && d.join("spec.toml").exists() {
            std::fs::copy(d.join("spec.toml"), out.join("spec.toml"))?;
            if d.join("sweep.json").exists() {
                std::fs::copy(d.join("sweep.json"), out.join("sweep.json"))?;
            }
        }
        for e in std::fs::read_dir(d)?.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with("reference_") && !out.join(&name).exists() {
                std::fs::copy(e.path(), out.join(&name))?;
            }
        }
    }
    results::write_csv(&results_path(out), &rows)?;
    results::write_csv(&snapshots_path(out), &snaps)?;
    if !preds.is_empty() {
        results::write_csv(&predict::predictions_path(out), &preds)?;
    }
    write_outputs(out)?;
    Ok(rows.len())
}
