//! Past one machine: experiments/slurm/ runs a sweep as a Slurm job array. Here the array's
//! tasks run as separate processes (the task script under bash with the variables Slurm sets),
//! the merge script joins them, and the merged results equal an unsharded run's: the same keys
//! and, in every compared column, the same values. submit.sh is run against a stand-in `sbatch`
//! that records what it was asked.

mod common;

use common::temp_dir;
use ppmlab::experiment::results::{read_csv, Row};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_ppmlab");

fn slurm(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/slurm")
        .join(name)
}

/// Columns that differ between two runs of one sweep by nature: times, memory, host.
const TIME_COLUMNS: &[&str] = &[
    "build_ms",
    "eye_ms",
    "photon_ms",
    "sort_ms",
    "gather_ms",
    "synthesis_ms",
    "wall_s",
];
const MEMORY_COLUMNS: &[&str] = &["device_memory_bytes", "peak_rss_bytes"];
const HOST_COLUMNS: &[&str] = &["device"];

/// Every results.csv column but the time, memory and host ones: the columns compared.
fn compared_columns() -> Vec<String> {
    ppmlab::experiment::results::csv_header::<Row>()
        .into_iter()
        .filter(|c| {
            ![TIME_COLUMNS, MEMORY_COLUMNS, HOST_COLUMNS]
                .iter()
                .any(|set| set.contains(&c.as_str()))
        })
        .collect()
}

/// results.csv as key → (column → text), over the compared columns.
fn table(dir: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let keep = compared_columns();
    let mut out = BTreeMap::new();
    for rec in r.records() {
        let rec = rec.unwrap();
        let row: BTreeMap<String, String> = head
            .iter()
            .zip(rec.iter())
            .filter(|(h, _)| keep.contains(h))
            .map(|(h, v)| (h.clone(), v.to_string()))
            .collect();
        out.insert(row["key"].clone(), row);
    }
    out
}

fn spec(dir: &Path) -> PathBuf {
    let p = dir.join("sweep.toml");
    std::fs::write(
        &p,
        "report = \"partitioners\"\nscenes = [\"cornell\"]\nresolutions = [\"24x20\"]\n\
         photons = [1500]\niterations = [3]\nbackends = [\"cpu\"]\n\
         partitioners = [\"hilbert\", \"morton\", \"object\"]\nworkgroups = [16, 32]\n\
         seeds = [1, 2]\nreference_spp = 4\nsnapshots = [1]\n",
    )
    .unwrap();
    p
}

#[test]
fn slurm_array_shards_merge_into_the_unsharded_results() {
    let d = temp_dir("slurm");
    let spec = spec(&d);
    let whole = d.join("whole");
    let o = Command::new(BIN)
        .arg("experiment")
        .arg(&spec)
        .arg("--out")
        .arg(&whole)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let n = 3;
    let out = d.join("array");
    for task in 0..n {
        let o = Command::new("bash")
            .arg(slurm("sweep-array.sbatch"))
            .arg(&spec)
            .arg(&out)
            .arg("--quiet")
            .env("PPMLAB", BIN)
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "0")
            .env("SLURM_ARRAY_TASK_COUNT", n.to_string())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "task {task}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.join(format!("shard-{task}/results.csv")).is_file());
    }
    let o = Command::new("bash")
        .arg(slurm("merge.sbatch"))
        .arg(&out)
        .arg(n.to_string())
        .env("PPMLAB", BIN)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("report.md").is_file());

    let (a, b) = (table(&whole), table(&out));
    assert_eq!(a.len(), 12, "2 seeds × 3 partitioners × 2 workgroups");
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "same keys"
    );
    let columns = compared_columns();
    for must in [
        "rmse",
        "filler_ratio",
        "predicted_tests_per_hitpoint",
        "hitpoints",
        "status",
    ] {
        assert!(columns.iter().any(|c| c == must), "{must} is compared");
    }
    for (k, row) in &a {
        assert_eq!(row.len(), columns.len(), "{k}: every compared column read");
        for c in &columns {
            assert_eq!(row[c], b[k][c], "{k}: column {c}");
        }
        assert_eq!(row["status"], "ok", "{k}: {}", row["error"]);
        assert!(!row["rmse"].is_empty(), "{k}: error metrics compared too");
    }
    // The snapshots join as well.
    let snaps = |dir: &Path| {
        let (s, _) =
            read_csv::<ppmlab::experiment::results::SnapshotRow>(&dir.join("snapshots.csv"))
                .unwrap();
        let mut v: Vec<String> = s
            .iter()
            .map(|x| format!("{}@{}:{}", x.key, x.iteration, x.rmse))
            .collect();
        v.sort();
        v
    };
    assert_eq!(snaps(&whole), snaps(&out));
    // And the GPU model's predictions (one row per run × shipped profile).
    let preds = |dir: &Path| {
        let (p, _) =
            read_csv::<ppmlab::experiment::predict::PredictionRow>(&dir.join("predictions.csv"))
                .unwrap();
        let mut v: Vec<String> = p
            .iter()
            .map(|x| format!("{}@{}:{}", x.key, x.profile, x.predicted_ms))
            .collect();
        v.sort();
        v
    };
    let whole_preds = preds(&whole);
    assert!(
        whole_preds.len() >= 12,
        "predictions written: {}",
        whole_preds.len()
    );
    assert_eq!(whole_preds, preds(&out), "merged predictions.csv");
    // A task outside an array, and a merge missing a shard, fail naming the cause.
    let o = Command::new("bash")
        .arg(slurm("sweep-array.sbatch"))
        .arg(&spec)
        .arg(&out)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("SLURM_ARRAY_TASK_ID"));
    let o = Command::new("bash")
        .arg(slurm("merge.sbatch"))
        .arg(&out)
        .arg("4")
        .env("PPMLAB", BIN)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard-3/results.csv is missing"));
}

#[test]
fn submit_asks_sbatch_for_the_array_and_a_dependent_merge() {
    let d = temp_dir("submit");
    let bin = d.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let log = d.join("sbatch.log");
    let fake = format!(
        "#!/bin/bash\necho \"$*\" >> {}\necho \"4242;cluster\"\n",
        log.display()
    );
    std::fs::write(bin.join("sbatch"), fake).unwrap();
    Command::new("chmod")
        .arg("+x")
        .arg(bin.join("sbatch"))
        .status()
        .unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = Command::new("bash")
        .arg(slurm("submit.sh"))
        .args([
            "experiments/partitioners.toml",
            "out/p",
            "5",
            "--partition=gpu",
            "--",
            "--quick",
        ])
        .env("PATH", &path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let calls: Vec<String> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(calls.len(), 2, "{calls:?}");
    assert!(
        calls[0].starts_with("--parsable --array=0-4 --partition=gpu ")
            && calls[0].ends_with("sweep-array.sbatch experiments/partitioners.toml out/p --quick"),
        "{}",
        calls[0]
    );
    assert!(
        calls[1].starts_with("--parsable --dependency=afterok:4242 --partition=gpu ")
            && calls[1].ends_with("merge.sbatch out/p 5"),
        "{}",
        calls[1]
    );
    for bad in ["0", "x", ""] {
        let o = Command::new("bash")
            .arg(slurm("submit.sh"))
            .args(["s.toml", "out", bad])
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(!o.status.success(), "N = {bad:?}");
    }
}
