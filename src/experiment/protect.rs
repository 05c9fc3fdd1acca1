//! Results are never destroyed by accident: a fresh sweep into a directory whose results.csv
//! holds another sweep's runs or an unfinished run of this one is refused (unless `--force`),
//! and so is a merge into a directory holding runs that none of the merged directories has, or
//! of a directory a sweep still writes into.

use super::results::{self, Row};
use super::results_path;
use crate::out_lock::OutDirLock;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// Runs of DIR/results.csv that a fresh start would lose: (runs not in `planned`, planned
/// runs missing from it, runs in it).
fn results_at_risk(dir: &Path, planned: &HashSet<String>) -> anyhow::Result<(usize, usize, usize)> {
    let (rows, _) = results::read_csv::<Row>(&results_path(dir))?;
    let keys: HashSet<&str> = rows.iter().map(|r| r.key.as_str()).collect();
    if keys.is_empty() {
        return Ok((0, 0, 0));
    }
    let foreign = keys.iter().filter(|k| !planned.contains(**k)).count();
    let missing = planned
        .iter()
        .filter(|k| !keys.contains(k.as_str()))
        .count();
    Ok((foreign, missing, keys.len()))
}

/// Refuses (unless `force`) to start a sweep afresh in `dir` when its results.csv holds runs
/// that would be lost: runs this sweep does not plan (another sweep's), or an unfinished run of
/// this sweep (some planned runs missing: `--resume` continues it). A finished run of the same
/// sweep is replaced without a word, as `render` replaces a finished render.
pub(super) fn protect_results(
    dir: &Path,
    planned: &HashSet<String>,
    force: bool,
) -> anyhow::Result<()> {
    let rp = results_path(dir);
    let (foreign, missing, n) = results_at_risk(dir, planned)?;
    let why = if foreign > 0 {
        format!(
            "holds the results of another sweep ({foreign} of its {n} runs are not in this one)"
        )
    } else if missing > 0 && n > 0 {
        format!(
            "holds an unfinished run of this sweep ({} of {} runs done)",
            planned.len() - missing,
            planned.len()
        )
    } else {
        return Ok(());
    };
    if force {
        eprintln!(
            "warning: --force: {} {why}; they are replaced",
            rp.display()
        );
        return Ok(());
    }
    anyhow::bail!(
        "--out {}: {} {why}; add to them with --resume, choose another --out, or pass --force \
         to replace them",
        dir.display(),
        rp.display()
    )
}

/// Refuses a merge into `out` when its results.csv holds runs that are in none of `dirs` (they
/// would be lost); `out` named among `dirs` keeps its runs.
pub(super) fn protect_merged(out: &Path, dirs: &[PathBuf]) -> anyhow::Result<()> {
    // A directory a sweep still writes into would lose its later runs.
    for d in dirs {
        if let Some(h) = OutDirLock::live_holder(d).filter(|h| h.pid != std::process::id()) {
            anyhow::bail!(
                "{}: a sweep still writes into it ({}); merge once it has ended",
                d.display(),
                h.describe()
            );
        }
    }
    let is_input = dirs.iter().any(|d| {
        d.canonicalize()
            .ok()
            .zip(out.canonicalize().ok())
            .is_some_and(|(a, b)| a == b)
    });
    if !is_input {
        let mut keys = HashSet::new();
        for d in dirs {
            keys.extend(
                results::read_csv::<Row>(&results_path(d))?
                    .0
                    .into_iter()
                    .map(|r| r.key),
            );
        }
        let (foreign, _, n) = results_at_risk(out, &keys)?;
        if foreign > 0 {
            anyhow::bail!(
                "--out {}: {} holds {foreign} of its {n} runs that are in none of the merged \
                 directories; name it among them to keep its runs, or choose another --out",
                out.display(),
                results_path(out).display()
            );
        }
    }
    Ok(())
}
