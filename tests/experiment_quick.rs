//! The shipped specs' `--quick` forms run to completion and write the CSV, JSON, report and
//! charts; resume loses and repeats no run; shards merge into the whole sweep; `plot` redraws.

mod common;

use ppmlab::experiment::report::{self, paper};
use ppmlab::experiment::{self, plan, results, spec::Spec, Options};
use ppmlab_clustering::Registry;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ppmlab-exp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(
    spec: &Path,
    out: &Path,
    resume: bool,
    shard: Option<(usize, usize)>,
) -> experiment::Summary {
    let opts = Options {
        out: out.to_path_buf(),
        resume,
        quick: true,
        shard,
        ..Default::default()
    };
    experiment::run_spec(spec, &opts, &Registry::with_builtins()).expect("sweep runs")
}

fn header(dir: &Path) -> Vec<String> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    r.headers().unwrap().iter().map(String::from).collect()
}

fn rows(dir: &Path) -> Vec<results::Row> {
    results::read_csv::<results::Row>(&dir.join("results.csv"))
        .unwrap()
        .0
}

const COLUMNS: &[&str] = &[
    "key",
    "status",
    "error",
    "scene",
    "width",
    "height",
    "photons",
    "backend",
    "device",
    "gather",
    "partitioner",
    "workgroup",
    "grid_divisions",
    "alpha",
    "seed",
    "hitpoints",
    "filler_ratio",
    "workgroups",
    "build_ms",
    "mean_cells_per_hitpoint",
    "predicted_tests_per_hitpoint",
    "eye_ms",
    "photon_ms",
    "sort_ms",
    "gather_ms",
    "synthesis_ms",
    "wall_s",
    "device_memory_bytes",
    "peak_rss_bytes",
    "rmse",
    "relative_rmse",
    "mean_relative_luminance_difference",
    "version",
];

/// Every table of a report writes each column's numbers in one format (per suffix: none, " %",
/// "×"): the same number of decimals, or scientific notation throughout; and no number token is
/// left unformatted.
fn assert_one_format_per_column(report: &str, name: &str) {
    assert!(
        !report.contains('\u{1}') && !report.contains('\u{2}'),
        "{name}: an unformatted number token"
    );
    let mut formats: HashMap<(usize, usize, &str), HashSet<String>> = HashMap::new();
    let mut table = 0;
    let mut in_table = false;
    for line in report.lines() {
        if !line.starts_with('|') {
            in_table = false;
            continue;
        }
        if !in_table {
            table += 1;
            in_table = true;
        }
        if line.starts_with("|---") {
            continue;
        }
        for (c, cell) in line.trim_matches('|').split(" | ").enumerate() {
            let cell = cell.trim();
            let (num, suffix) = if let Some(n) = cell.strip_suffix(" %") {
                (n, " %")
            } else if let Some(n) = cell.strip_suffix('×') {
                (n, "×")
            } else {
                (cell, "")
            };
            if num.parse::<f64>().is_err() || num.starts_with('+') {
                continue;
            }
            let class = if num.contains('e') {
                "scientific".to_string()
            } else {
                format!(
                    "{} decimals",
                    num.split_once('.').map_or(0, |(_, d)| d.len())
                )
            };
            formats.entry((table, c, suffix)).or_default().insert(class);
        }
    }
    for ((t, c, suffix), f) in &formats {
        assert!(
            f.len() == 1,
            "{name}: table {t} column {c} (suffix {suffix:?}) mixes formats {f:?}"
        );
    }
}

/// Runs a shipped spec's quick form and checks every output.
fn check_spec(name: &str, charts: &[&str]) -> PathBuf {
    let spec = root().join("experiments").join(format!("{name}.toml"));
    let out = tmp(name);
    let s = run(&spec, &out, false, None);
    let planned = plan::expand(&Spec::load(&spec).unwrap(), true)
        .unwrap()
        .len();
    assert_eq!(s.planned, planned);
    let h = header(&out);
    for c in COLUMNS {
        assert!(
            h.iter().any(|x| x == c),
            "{name}: results.csv lacks column {c}; has {h:?}"
        );
    }
    let rs = rows(&out);
    assert_eq!(rs.len(), planned, "{name}: one row per run");
    let keys: HashSet<&str> = rs.iter().map(|r| r.key.as_str()).collect();
    assert_eq!(keys.len(), rs.len(), "{name}: keys are unique");
    let figures = |r: &results::Row| {
        assert!(
            r.gather_ms.is_some() && r.wall_s.is_some() && r.filler_ratio.is_some(),
            "{name}: {} lacks figures",
            r.key
        );
    };
    for r in rs.iter().filter(|r| r.backend == "cpu") {
        assert!(r.ok(), "{name}: CPU run failed: {} — {}", r.key, r.error);
        figures(r);
    }
    let opencl: Vec<&results::Row> = rs.iter().filter(|r| r.backend == "opencl").collect();
    if !opencl.is_empty() && common::opencl() {
        // A device exists: every OpenCL run succeeds, on OpenCL.
        let failed: Vec<String> = opencl
            .iter()
            .filter(|r| !r.ok())
            .map(|r| format!("{} — {}", r.key, r.error))
            .collect();
        assert!(
            failed.is_empty(),
            "{name}: {} of {} OpenCL runs failed with an OpenCL device present:\n{}",
            failed.len(),
            opencl.len(),
            failed.join("\n")
        );
        for r in &opencl {
            assert_eq!(
                r.backend_used, "opencl",
                "{name}: {} ran on {}",
                r.key, r.backend_used
            );
            figures(r);
        }
    } else {
        for r in opencl.iter().filter(|r| !r.ok()) {
            assert!(!r.error.is_empty(), "{name}: a failed row holds its error");
        }
    }
    assert!(
        rs.iter()
            .all(|r| r.backend == "cpu" || r.backend == "opencl"),
        "{name}: a backend this test does not check"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert_one_format_per_column(&report, name);
    assert!(
        report.contains("**Commit**")
            && report.contains("ppmlab ")
            && report.contains("**Devices**")
            && report.contains("**Settings**"),
        "{name}: report header"
    );
    for c in charts {
        for ext in ["png", "svg"] {
            let p = out.join(format!("{c}.{ext}"));
            assert!(
                p.exists() && std::fs::metadata(&p).unwrap().len() > 1000,
                "{name}: chart {} missing",
                p.display()
            );
        }
        assert!(
            report.contains(&format!("({c}.png)")),
            "{name}: report embeds {c}"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), planned);
    out
}

/// The paper section's Markdown tables: body rows (cells trimmed) by (table number, the
/// `**Backend `b`**` sub-heading above them, or "").
fn report_tables(report: &str) -> HashMap<(u32, String), Vec<Vec<String>>> {
    let (mut table, mut backend) = (0u32, String::new());
    let mut out: HashMap<(u32, String), Vec<Vec<String>>> = HashMap::new();
    for line in report.lines() {
        if let Some(rest) = line.strip_prefix("### Table ") {
            table = rest.split(' ').next().unwrap().parse().unwrap();
            backend.clear();
        } else if line.starts_with("## ") || line.starts_with("### ") {
            table = 0;
        } else if let Some(rest) = line.strip_prefix("**Backend `") {
            backend = rest.split('`').next().unwrap().to_string();
        } else if table > 0 && line.starts_with('|') && !line.starts_with("|---") {
            let cells: Vec<String> = line
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect();
            if cells[0] != "block" && cells[0] != "variant" {
                out.entry((table, backend.clone())).or_default().push(cells);
            }
        }
    }
    out
}

/// True when a report cell shows `v` with `suffix` to the precision it shows (within half a
/// unit of its last digit), or "—" for no value. The report picks one format per column, so a
/// cell's digits depend on its column; its value must not.
fn shows(cell: &str, v: Option<f64>, suffix: &str) -> bool {
    let Some(x) = v.filter(|x| x.is_finite()) else {
        return cell == "—";
    };
    let Some(num) = cell.strip_suffix(suffix) else {
        return false;
    };
    let Ok(shown) = num.parse::<f64>() else {
        return false;
    };
    let decimals = |m: &str| m.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let unit = match num.split_once('e') {
        Some((m, e)) => 10f64.powi(e.parse::<i32>().unwrap() - decimals(m)),
        None => 10f64.powi(-decimals(num)),
    };
    (shown - x).abs() <= 0.5 * unit * (1.0 + 1e-9)
}

/// The value of a ratio cell: ours / theirs.
fn ratio_of(ours: Option<f64>, theirs: f64) -> Option<f64> {
    ours.filter(|_| theirs > 0.0).map(|a| a / theirs)
}

type Pick = fn(&results::Row) -> Option<f64>;

/// Every measured cell of the paper-tables report is the formatted median of the matching
/// rows of this run's results.csv (one row each in the quick form); the paper's columns hold
/// the paper's figures and the ratios divide the two.
fn check_paper_tables(out: &Path, device: bool) {
    let all = rows(out);
    assert!(
        all.iter().all(|r| (r.width, r.height) == (64, 56)),
        "the quick form runs one size, 64×56: the large-size columns stay empty"
    );
    let report_md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let tables = report_tables(&report_md);
    let ok_in = |label: &str| -> Vec<&results::Row> {
        all.iter().filter(|r| r.ok() && r.in_group(label)).collect()
    };
    let med = |rows: &[&results::Row], keep: &dyn Fn(&results::Row) -> bool, pick: Pick| {
        report::median(
            &rows
                .iter()
                .filter(|r| keep(r))
                .filter_map(|r| pick(r))
                .collect::<Vec<_>>(),
        )
    };
    // Tables 1 and 2: per-stage medians, OpenCL and CPU columns.
    let stages: [(&str, Pick); 5] = [
        ("ray tracing", |r| r.eye_ms),
        ("photon tracing", |r| r.photon_ms),
        ("hitpoint illumination", |r| r.gather_ms),
        ("synthesis", |r| r.synthesis_ms),
        ("(photon sort / kd-tree build", |r| r.sort_ms),
    ];
    for (n, label, paper_rows) in [(1, "table1", &paper::TABLE1), (2, "table2", &paper::TABLE2)] {
        let rs = ok_in(label);
        let t = &tables[&(n, String::new())];
        assert_eq!(t.len(), stages.len(), "Table {n}: one row per stage");
        for (i, (name, pick)) in stages.iter().enumerate() {
            let row = &t[i];
            assert!(row[0].starts_with(name), "Table {n} row {i}: {row:?}");
            let og = med(&rs, &|r| r.backend_used == "opencl", *pick);
            let oc = med(&rs, &|r| r.backend_used == "cpu", *pick);
            assert!(
                shows(&row[2], og, ""),
                "Table {n}, {name}, ours OpenCL: {row:?} {og:?}"
            );
            assert!(
                shows(&row[5], oc, ""),
                "Table {n}, {name}, ours CPU: {row:?} {oc:?}"
            );
            assert!(
                oc.is_some() && (og.is_some() || !device),
                "Table {n}, {name}: measured"
            );
            if let Some((_, pg, pc)) = paper_rows.get(i) {
                assert!(
                    shows(&row[1], Some(*pg), ""),
                    "Table {n}, {name}, paper GPU: {row:?}"
                );
                assert!(
                    shows(&row[3], ratio_of(og, *pg), "×"),
                    "Table {n}, {name}, GPU ratio: {row:?}"
                );
                assert!(
                    shows(&row[4], Some(*pc), ""),
                    "Table {n}, {name}, paper CPU: {row:?}"
                );
                assert!(
                    shows(&row[6], ratio_of(oc, *pc), "×"),
                    "Table {n}, {name}, CPU ratio: {row:?}"
                );
            }
        }
    }
    // Table 3: the OpenCL ladder; the CPU's kd-tree in one line.
    let rs = ok_in("table3");
    let gather_of = |b: &'static str, g: &'static str, d: &'static str| {
        med(
            &rs,
            &move |r| r.backend_used == b && r.gather == g && r.distance == d,
            |r| r.gather_ms,
        )
    };
    if device {
        let t = &tables[&(3, "opencl".to_string())];
        assert_eq!(
            t.len(),
            paper::TABLE3.len() + 1,
            "Table 3: the rungs and the speed-up"
        );
        for (row, (name, g, d, p1, _)) in t.iter().zip(paper::TABLE3) {
            assert_eq!(row[0], format!("{name} (`{g}`, {d})"));
            let o = gather_of("opencl", g, d);
            assert!(o.is_some(), "Table 3, {g} {d}: measured");
            assert!(
                shows(&row[1], Some(p1), ""),
                "Table 3, {g} {d}, paper: {row:?}"
            );
            assert!(
                shows(&row[2], o, ""),
                "Table 3, {g} {d}, ours small: {row:?}"
            );
            assert!(
                shows(&row[3], ratio_of(o, p1), "×"),
                "Table 3, {g} {d}, ratio: {row:?}"
            );
            assert_eq!(row[5], "—", "Table 3, {g} {d}, ours large (one size)");
        }
        let (naive, last) = (
            gather_of("opencl", "naive", "builtin").unwrap(),
            gather_of("opencl", "hitpoint-sorted-local", "manual").unwrap(),
        );
        let speed = &t[paper::TABLE3.len()];
        assert_eq!(
            speed[2],
            format!("{:.1}×", naive / last),
            "Table 3, speed-up"
        );
    } else {
        assert!(!tables.contains_key(&(3, "opencl".to_string())));
    }
    let kd = med(&rs, &|r| r.backend_used == "cpu", |r| r.gather_ms);
    let line = format!(
        "{} ms at the small size, — ms at the large size",
        report::f(kd)
    );
    assert!(
        kd.is_some() && report_md.contains(&line),
        "Table 3, CPU kd-tree: {line}"
    );
    // Table 4: per backend, the paper's two rows, ours only, and the k-means filler share.
    let rs = ok_in("table4");
    let backends: &[&str] = if device { &["opencl", "cpu"] } else { &["cpu"] };
    for &b in backends {
        let t = &tables[&(4, b.to_string())];
        let mut extra = Vec::new();
        for row in t {
            let cell = row[0].as_str();
            let (expect, suffix) = if let Some(rest) = cell.strip_prefix("ours only: `") {
                let (g, p) = rest.split_once("`, ").unwrap();
                extra.push((g.to_string(), p.to_string()));
                let v = med(
                    &rs,
                    &|r| r.backend_used == b && r.gather == g && r.partitioner == p,
                    |r| r.gather_ms,
                );
                (v, "")
            } else if cell == "k-means filler share" {
                assert!(
                    shows(&row[4], Some(paper::KMEANS_FILLER_1080P * 100.0), " %"),
                    "{row:?}"
                );
                let v = med(&rs, &|r| r.partitioner == "kmeans", |r| r.filler_ratio);
                (v.map(|x| x * 100.0), " %")
            } else {
                let (_, g, p1, _) = paper::TABLE4
                    .iter()
                    .find(|(name, g, _, _)| cell == format!("{name} (`{g}`, kmeans)"))
                    .unwrap_or_else(|| panic!("Table 4, {b}: unexpected row {row:?}"));
                assert!(
                    shows(&row[1], Some(*p1), ""),
                    "Table 4, {b}, {g}, paper: {row:?}"
                );
                let o = med(
                    &rs,
                    &|r| {
                        r.backend_used == b
                            && r.gather == *g
                            && r.distance == "manual"
                            && r.partitioner == "kmeans"
                    },
                    |r| r.gather_ms,
                );
                assert!(
                    shows(&row[3], ratio_of(o, *p1), "×"),
                    "Table 4, {b}, {g}, ratio: {row:?}"
                );
                (o, "")
            };
            assert!(
                shows(&row[2], expect, suffix),
                "Table 4, {b}: {cell}, ours small: {row:?} {expect:?}"
            );
            assert_eq!(row[5], "—", "Table 4, {b}: {cell}, ours large (one size)");
        }
        let mut want: Vec<(String, String)> = rs
            .iter()
            .filter(|r| {
                r.backend_used == b
                    && !(r.partitioner == "kmeans"
                        && (r.gather == "grid" || r.gather == "hitpoint-sorted-local"))
            })
            .map(|r| (r.gather.clone(), r.partitioner.clone()))
            .collect();
        want.sort();
        want.dedup();
        extra.sort();
        assert_eq!(
            extra, want,
            "Table 4, {b}: one 'ours only' row per other run"
        );
        assert!(
            t.iter().any(|row| row[2] != "—"),
            "Table 4, {b}: some cell measured"
        );
    }
}

#[test]
fn paper_tables_quick() {
    let out = check_spec(
        "paper-tables",
        &["paper_stages_table1", "paper_stages_table2", "paper_ladder"],
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Table 1") && report.contains("Table 3") && report.contains("Table 4"));
    if ppmlab::opencl::device_available() {
        // The beyond group: each rung beside grid-thread of the same size and layout.
        let beyond = report
            .split("### Beyond the paper")
            .nth(1)
            .expect("a beyond section");
        for rung in ["`grid-thread`, hilbert | ", "`grid-adaptive`, hilbert | "] {
            assert!(beyond.contains(rung), "{rung}: {beyond}");
        }
        let base = beyond
            .lines()
            .find(|l| l.contains("`grid-thread`, hilbert"))
            .unwrap();
        let ratio = base
            .trim_matches('|')
            .split('|')
            .next_back()
            .unwrap()
            .trim();
        assert_eq!(
            ratio.strip_suffix('×').and_then(|r| r.parse::<f64>().ok()),
            Some(1.0),
            "{base}"
        );
    }
    check_paper_tables(&out, ppmlab::opencl::device_available());
}

#[test]
fn partitioners_quick() {
    let device = common::opencl();
    let mut charts = vec!["partitioners_tests", "partitioners_build"];
    if device {
        charts.push("partitioners_filler_gather_opencl");
    }
    let out = check_spec("partitioners", &charts);
    // The CPU's kd-tree gather never reads the layout: no chart of its gather time against the
    // layout, and its rows record what ran.
    assert!(!out.join("partitioners_filler_gather_cpu.png").exists());
    let rs = rows(&out);
    for r in rs.iter().filter(|r| r.backend_used == "cpu") {
        assert_eq!(r.gather_used, "kd-tree", "{}", r.key);
        assert!(
            r.warnings.contains("--count-tests has no effect"),
            "{}",
            r.warnings
        );
    }
    if device {
        for r in rs.iter().filter(|r| r.backend_used == "opencl") {
            assert_eq!(r.gather_used, "grid");
            // The device counted the render's last gather, and what the layout predicts for the
            // same radii and photons is exactly what the device staged.
            let (st, pr) = (
                r.staged_tests_per_hitpoint.unwrap(),
                r.predicted_tests_per_hitpoint.unwrap(),
            );
            assert!(
                (st - pr).abs() <= 1e-9 * pr,
                "{}: staged {st} vs predicted {pr}",
                r.key
            );
            assert!(
                r.ideal_tests_per_hitpoint.is_some() && r.measured_tests_per_hitpoint.is_some()
            );
        }
    }
    let parts: HashSet<&str> = rs.iter().map(|r| r.partitioner.as_str()).collect();
    let ws: HashSet<usize> = rs.iter().map(|r| r.workgroup).collect();
    assert_eq!(
        parts.len(),
        Registry::with_builtins().names().len(),
        "every partitioner"
    );
    assert_eq!(ws, HashSet::from([32, 64, 128, 256]));
    assert!(rs
        .iter()
        .filter(|r| r.ok())
        .all(|r| r.predicted_tests_per_hitpoint.is_some()));
    assert!(std::fs::read_to_string(out.join("report.md"))
        .unwrap()
        .contains("Pareto front"));
}

#[test]
fn convergence_quick() {
    let out = check_spec(
        "convergence",
        &["convergence_alpha_time", "convergence_alpha_iterations"],
    );
    let (snaps, _) = results::read_csv::<results::SnapshotRow>(&out.join("snapshots.csv")).unwrap();
    let rs = rows(&out);
    for r in rs.iter().filter(|r| r.ok()) {
        assert!(r.rmse.is_some(), "error against the reference");
        let n = snaps.iter().filter(|s| s.key == r.key).count();
        assert!(n >= 3, "{}: {n} checkpoints", r.key);
    }
    assert!(std::fs::read_dir(&out).unwrap().flatten().any(|e| e
        .file_name()
        .to_string_lossy()
        .starts_with("reference_cornell-caustics_")));
    for r in rs.iter().filter(|r| r.ok()) {
        let (c, n) = (
            r.corrected_rmse.expect("corrected RMSE"),
            r.reference_noise_rmse.expect("reference noise"),
        );
        assert!(
            c >= 0.0 && n > 0.0 && c <= r.rmse.unwrap() + 1e-12,
            "{}: corrected {c}, noise {n}, rmse {:?}",
            r.key,
            r.rmse
        );
    }
    assert!(
        snaps.iter().all(|s| s.corrected_rmse.is_some()),
        "checkpoints carry the corrected RMSE"
    );
    assert!(
        std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().ends_with("_variance.exr")),
        "the reference's variance is cached"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("slope vs log N")
            && report.contains("time to target")
            && report.contains("corrected RMSE")
    );
}

#[test]
fn stability_quick() {
    let out = check_spec(
        "stability",
        &[
            "stability_seeds_filler",
            "stability_seeds_gather",
            "stability_cases",
        ],
    );
    let rs = rows(&out);
    for case in [
        "huge-beside-tiny",
        "many-small-objects",
        "caustic-crowding",
        "grazing-camera",
        "w-larger-than-objects",
        "grid-n-tiny",
        "grid-n-huge",
    ] {
        assert!(rs.iter().any(|r| r.in_group(case)), "case {case} ran");
    }
    assert!(std::fs::read_to_string(out.join("report.md"))
        .unwrap()
        .contains("What degraded most"));
}

/// A small inline spec for resume and shard tests.
fn small_spec(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("small.toml");
    std::fs::write(
        &p,
        "report = \"partitioners\"\nscenes = [\"cornell\"]\nresolutions = [\"48x42\"]\nphotons = [2000]\niterations = [1]\nbackends = [\"cpu\", \"opencl\"]\npartitioners = [\"hilbert\", \"morton\", \"object\"]\nworkgroups = [32, 64]\n[quick]\nseeds = [1, 2]\n",
    )
    .unwrap();
    p
}

#[test]
fn resume_repeats_and_loses_nothing() {
    let base = tmp("resume");
    let spec = small_spec(&base);
    let out = base.join("out");
    let s = run(&spec, &out, false, None);
    assert_eq!(s.planned, 24);
    let full = rows(&out);
    // Simulate an interruption: drop the last 5 rows and leave a half-written line.
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let kept = lines[..lines.len() - 5].join("\n");
    let cut = &lines[lines.len() - 5][..20];
    std::fs::write(out.join("results.csv"), format!("{kept}\n{cut}")).unwrap();
    let s2 = run(&spec, &out, true, None);
    assert_eq!(s2.skipped, 19, "finished runs are skipped");
    assert_eq!(s2.ok + s2.failed, 5, "only the missing runs ran");
    let after = rows(&out);
    assert_eq!(after.len(), full.len());
    let keys: HashSet<&str> = after.iter().map(|r| r.key.as_str()).collect();
    assert_eq!(keys.len(), after.len(), "no run repeated");
    assert_eq!(
        keys,
        full.iter().map(|r| r.key.as_str()).collect::<HashSet<_>>(),
        "all rows exist"
    );
    for (a, b) in full.iter().zip(&after).take(19) {
        assert_eq!(a, b, "finished rows are kept as they were");
    }
    // A resume with nothing left does nothing.
    let s3 = run(&spec, &out, true, None);
    assert_eq!((s3.skipped, s3.ok + s3.failed), (24, 0));
}

/// A results.csv written by an older version (a column missing) is rewritten in this version's
/// columns on resume; its rows are kept and new rows line up with the header.
#[test]
fn resume_upgrades_an_older_results_csv() {
    let base = tmp("upgrade");
    let spec = small_spec(&base);
    let out = base.join("out");
    run(&spec, &out, false, None);
    let full = rows(&out);
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let drop = head
        .iter()
        .position(|c| *c == "staged_tests_per_hitpoint")
        .expect("the column exists");
    // Old file: without that column, and without its last 3 rows.
    let lines: Vec<&str> = text.lines().collect();
    let old: Vec<String> = lines[..lines.len() - 3]
        .iter()
        .map(|l| {
            let mut r = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(l.as_bytes());
            let rec = r.records().next().unwrap().unwrap();
            let mut w = csv::Writer::from_writer(Vec::new());
            w.write_record(
                rec.iter()
                    .enumerate()
                    .filter(|(i, _)| *i != drop)
                    .map(|(_, f)| f),
            )
            .unwrap();
            String::from_utf8(w.into_inner().unwrap())
                .unwrap()
                .trim_end()
                .to_string()
        })
        .collect();
    std::fs::write(out.join("results.csv"), old.join("\n") + "\n").unwrap();
    let s = run(&spec, &out, true, None);
    assert_eq!(s.ok + s.failed, 3, "only the missing runs ran");
    assert_eq!(
        header(&out),
        head.iter().map(|c| c.to_string()).collect::<Vec<_>>(),
        "the header is this version's"
    );
    let after = rows(&out);
    assert_eq!(after.len(), full.len(), "every row reads back");
    for (a, b) in full.iter().zip(&after).take(full.len() - 3) {
        assert_eq!(a.key, b.key);
        assert_eq!(a.gather_ms, b.gather_ms, "old rows keep their figures");
        assert_eq!(
            b.staged_tests_per_hitpoint, None,
            "the missing column reads as empty"
        );
    }
}

#[test]
fn shards_merge_into_the_whole_sweep() {
    let base = tmp("shard");
    let spec = small_spec(&base);
    let (a, b, c) = (base.join("s0"), base.join("s1"), base.join("s2"));
    let n: usize = [(&a, 0), (&b, 1), (&c, 2)]
        .iter()
        .map(|(d, i)| run(&spec, d, false, Some((*i, 3))).planned)
        .sum();
    assert_eq!(n, 24);
    let merged = base.join("merged");
    assert_eq!(experiment::merge(&merged, &[a.clone(), b, c]).unwrap(), 24);
    let rs = rows(&merged);
    let want: HashSet<String> = plan::expand(&Spec::load(&spec).unwrap(), true)
        .unwrap()
        .iter()
        .map(|r| r.params.key())
        .collect();
    assert_eq!(
        rs.iter().map(|r| r.key.clone()).collect::<HashSet<_>>(),
        want
    );
    assert!(merged.join("report.md").exists() && merged.join("partitioners_tests.png").exists());
    // `ppmlab plot DIR` redraws from results.csv alone.
    std::fs::remove_file(merged.join("report.md")).unwrap();
    std::fs::remove_file(merged.join("partitioners_tests.png")).unwrap();
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_ppmlab"))
        .arg("plot")
        .arg(&merged)
        .status()
        .unwrap();
    assert!(st.success());
    assert!(merged.join("report.md").exists() && merged.join("partitioners_tests.png").exists());
    // The CLI merge form.
    let m2 = base.join("merged-cli");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_ppmlab"))
        .args(["experiment", "merge", "--out"])
        .arg(&m2)
        .arg(&a)
        .arg(base.join("s1"))
        .status()
        .unwrap();
    assert!(st.success());
    assert_eq!(rows(&m2).len(), 16);
}

#[test]
fn unknown_spec_keys_are_refused_with_the_valid_ones() {
    let d = tmp("badspec");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("bad.toml");
    std::fs::write(&p, "scenes = [\"cornell\"]\nworkgroup = [64]\n").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ppmlab"))
        .arg("experiment")
        .arg(&p)
        .arg("--out")
        .arg(d.join("o"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("unknown key 'workgroup'") && e.contains("workgroups"),
        "{e}"
    );
}

#[test]
fn csv_loads_with_the_python_csv_module() {
    let base = tmp("py");
    let spec = small_spec(&base);
    let out = base.join("out");
    run(&spec, &out, false, Some((0, 4)));
    let script = "import csv,sys\nr=list(csv.DictReader(open(sys.argv[1])))\nassert len(r)==6, len(r)\nfor x in r:\n    assert x['status'] in ('ok','failed')\n    if x['status']=='ok': float(x['gather_ms']); float(x['filler_ratio']); float(x['wall_s'])\nprint('ok')\n";
    match std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(out.join("results.csv"))
        .output()
    {
        Ok(o) => assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr)),
        Err(_) => eprintln!("python3 not found; skipped"),
    }
}
