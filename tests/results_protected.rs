//! Results are never destroyed: a new render into a directory holding an unfinished render is
//! refused (unless --force), a finished one is replaced; a sweep into a directory holding
//! another sweep's results is refused (unless --resume or --force); `compare --error-map` never
//! overwrites an input; an output directory is locked while a render or sweep writes into it;
//! Ctrl-C ends a sweep with exit status 130 as it ends a render.

mod common;

use common::{run, stderr, temp_dir};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_ppmlab");

fn render_args(out: &Path, iterations: u32, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "render",
        "--backend",
        "cpu",
        "--width",
        "12",
        "--height",
        "10",
        "--photons",
        "500",
        "--seed",
        "3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend(["--iterations".into(), iterations.to_string()]);
    v.extend(["--out".into(), out.display().to_string()]);
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn render(out: &Path, iterations: u32, extra: &[&str]) -> Output {
    Command::new(BIN)
        .args(render_args(out, iterations, extra))
        .output()
        .unwrap()
}

fn done(dir: &Path) -> u64 {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).unwrap()).unwrap();
    v["iterations_done"].as_u64().unwrap()
}

#[test]
fn a_new_render_over_an_unfinished_one_is_refused_unless_forced() {
    let d = temp_dir("protect-render");
    assert_eq!(
        render(&d, 10, &["--stop-after", "4"]).status.code(),
        Some(130)
    );
    let ck = std::fs::read(d.join("checkpoint.bin")).unwrap();
    let exr = std::fs::read(d.join("render.exr")).unwrap();
    // Case 1: the same settings; case 2: other settings; case 3: --resume of another directory
    // written into this one.
    let other = temp_dir("protect-render-src");
    assert_eq!(
        render(&other, 10, &["--stop-after", "2"]).status.code(),
        Some(130)
    );
    let attempts: [Vec<String>; 3] = [
        render_args(&d, 10, &[]),
        render_args(&d, 3, &["--alpha", "0.5"]),
        vec![
            "render".into(),
            "--resume".into(),
            other.display().to_string(),
            "--out".into(),
            d.display().to_string(),
        ],
    ];
    for args in &attempts {
        let o = Command::new(BIN).args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        let resume = format!("ppmlab render --resume {}", d.display());
        assert!(
            e.contains(&d.display().to_string())
                && e.contains("unfinished render (4 of 10 iterations done)")
                && e.contains(&resume)
                && e.contains("--force"),
            "{args:?}: {e}"
        );
        assert_eq!(
            std::fs::read(d.join("checkpoint.bin")).unwrap(),
            ck,
            "checkpoint kept"
        );
        assert_eq!(
            std::fs::read(d.join("render.exr")).unwrap(),
            exr,
            "image kept"
        );
    }
    // --force starts over (and says so).
    let o = render(&d, 3, &["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(done(&d), 3);
}

#[test]
fn a_new_render_over_a_finished_one_needs_no_flag() {
    let d = temp_dir("protect-finished");
    assert!(render(&d, 4, &[]).status.success());
    assert!(d.join("checkpoint.bin").exists(), "the final state is kept");
    // Rerun with other settings, then with none kept, then again.
    for (n, extra) in [
        (6, &[][..]),
        (5, &["--no-final-checkpoint"][..]),
        (3, &[][..]),
    ] {
        let o = render(&d, n, extra);
        assert!(o.status.success(), "{n}: {}", stderr(&o));
        assert_eq!(done(&d), n as u64);
    }
    // An interrupted render resumed to its end is finished: a new render replaces it.
    let i = temp_dir("protect-resumed");
    assert_eq!(
        render(&i, 6, &["--stop-after", "2"]).status.code(),
        Some(130)
    );
    assert!(run(&["render", "--resume", i.to_str().unwrap()])
        .status
        .success());
    assert!(render(&i, 2, &[]).status.success());
}

#[test]
fn a_checkpoint_this_ppmlab_cannot_read_is_not_replaced_silently() {
    let d = temp_dir("protect-unreadable");
    assert_eq!(
        render(&d, 10, &["--stop-after", "3"]).status.code(),
        Some(130)
    );
    let path = d.join("checkpoint.bin");
    let mut b = std::fs::read(&path).unwrap();
    b[8..12].copy_from_slice(&1u32.to_le_bytes());
    for (what, bytes) in [("older format", b.clone()), ("garbage", b"hello".to_vec())] {
        std::fs::write(&path, &bytes).unwrap();
        let o = render(&d, 2, &[]);
        assert_eq!(o.status.code(), Some(1), "{what}: {}", stderr(&o));
        // No `--resume` offered: this ppmlab cannot resume it.
        assert!(
            stderr(&o).contains("cannot resume")
                && stderr(&o).contains("--force")
                && !stderr(&o).contains("--resume"),
            "{what}: {}",
            stderr(&o)
        );
        assert_eq!(std::fs::read(&path).unwrap(), bytes, "{what}: kept");
    }
    assert!(render(&d, 2, &["--force"]).status.success());
}

/// Waits until `path` exists (the child still running), up to a minute.
fn wait_for(path: &Path, child: &mut std::process::Child) {
    let t = Instant::now();
    while !path.exists() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        assert!(child.try_wait().unwrap().is_none(), "the child ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn interrupt(child: std::process::Child) -> Output {
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    child.wait_with_output().unwrap()
}

#[test]
fn a_second_render_into_a_locked_directory_fails_at_once_naming_the_holder() {
    let d = temp_dir("lock");
    let mut first = Command::new(BIN)
        .args(render_args(&d, 1_000_000, &["--checkpoint-every", "5"]))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&d.join(".ppmlab.lock"), &mut first);
    // A new render, a resume into it and a sweep into it are all refused.
    let spec = d.join("s.toml");
    std::fs::write(
        &spec,
        "scenes = [\"cornell\"]\nresolutions = [\"8x8\"]\nphotons = [100]\niterations = [1]\n",
    )
    .unwrap();
    for args in [
        render_args(&d, 2, &["--force"]),
        vec![
            "experiment".to_string(),
            spec.display().to_string(),
            "--out".into(),
            d.display().to_string(),
        ],
    ] {
        let o = Command::new(BIN).args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains(&format!("pid {}", first.id()))
                && e.contains("another ppmlab writes into this directory")
                && e.contains(&d.display().to_string()),
            "{e}"
        );
    }
    assert!(first.try_wait().unwrap().is_none(), "the holder still runs");
    // The holder ends on Ctrl-C (130) and releases the lock; then a render runs there.
    let o = interrupt(first);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(
        !d.join(".ppmlab.lock").exists(),
        "the lock is released on exit"
    );
    let o = run(&[
        "render",
        "--resume",
        d.to_str().unwrap(),
        "--iterations",
        &(done(&d) + 2).to_string(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_stale_lock_is_taken_over_with_a_warning() {
    let d = temp_dir("stale-lock");
    // A process that has ended: its pid runs nothing now (or another process, started later).
    let mut gone = Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    let host = hostname();
    let lock = serde_json::json!({
        "pid": pid, "host": host, "start": 1, "command": "ppmlab render", "since_unix_s": 0
    });
    std::fs::write(d.join(".ppmlab.lock"), lock.to_string()).unwrap();
    let o = render(&d, 2, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("took over a stale lock") && stderr(&o).contains(&format!("pid {pid}")),
        "{}",
        stderr(&o)
    );
    assert!(!d.join(".ppmlab.lock").exists());
    // A lock of another host is respected (it cannot be checked from here).
    let lock = serde_json::json!({
        "pid": pid, "host": "another-host.example", "start": null, "command": "ppmlab render",
        "since_unix_s": 0
    });
    std::fs::write(d.join(".ppmlab.lock"), lock.to_string()).unwrap();
    let o = render(&d, 2, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("another-host.example"),
        "{}",
        stderr(&o)
    );
    // A damaged lock is respected and says how to clear it.
    std::fs::write(d.join(".ppmlab.lock"), "{").unwrap();
    let o = render(&d, 2, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("cannot be read") && stderr(&o).contains("remove"),
        "{}",
        stderr(&o)
    );
}

fn spec(dir: &Path, name: &str, photons: &[u32]) -> std::path::PathBuf {
    let p = dir.join(format!("{name}.toml"));
    let list: Vec<String> = photons.iter().map(|x| x.to_string()).collect();
    std::fs::write(
        &p,
        format!(
            "scenes = [\"cornell\"]\nresolutions = [\"8x8\"]\nphotons = [{}]\niterations = [1]\n",
            list.join(", ")
        ),
    )
    .unwrap();
    p
}

fn experiment(spec: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut c = Command::new(BIN);
    c.arg("experiment")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .arg("--quiet");
    c.args(extra).output().unwrap()
}

fn csv_rows(dir: &Path) -> usize {
    ppmlab::experiment::results::read_csv::<ppmlab::experiment::results::Row>(
        &dir.join("results.csv"),
    )
    .unwrap()
    .0
    .len()
}

#[test]
fn a_sweep_over_another_sweeps_results_is_refused_unless_resumed_or_forced() {
    let d = temp_dir("protect-sweep");
    let (a, b) = (spec(&d, "a", &[100, 200]), spec(&d, "b", &[300]));
    let out = d.join("out");
    assert!(experiment(&a, &out, &[]).status.success());
    let before = std::fs::read(out.join("results.csv")).unwrap();
    let o = experiment(&b, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("results.csv holds the results of another sweep (2 of its 2 runs")
            && e.contains("--resume")
            && e.contains("--force"),
        "{e}"
    );
    assert_eq!(
        std::fs::read(out.join("results.csv")).unwrap(),
        before,
        "kept"
    );
    assert!(
        std::fs::read_to_string(out.join("spec.toml"))
            .unwrap()
            .contains("100, 200"),
        "spec kept"
    );
    // The same sweep finished: a rerun replaces it without a flag.
    assert!(experiment(&a, &out, &[]).status.success());
    assert_eq!(csv_rows(&out), 2);
    // An unfinished run of the same sweep (a row lost) is refused too, naming --resume.
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(out.join("results.csv"), lines[..2].join("\n") + "\n").unwrap();
    let o = experiment(&a, &out, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("unfinished run of this sweep (1 of 2 runs done)"),
        "{}",
        stderr(&o)
    );
    assert!(experiment(&a, &out, &["--resume"]).status.success());
    assert_eq!(csv_rows(&out), 2);
    // --resume adds another sweep's runs; --force replaces them.
    assert!(experiment(&b, &out, &["--resume"]).status.success());
    assert_eq!(csv_rows(&out), 3);
    let o = experiment(&a, &out, &["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(csv_rows(&out), 2);
    // --groups or --shard plan part of a sweep: the other runs would be lost, so refused.
    let o = experiment(&a, &out, &["--shard", "0/2"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("another sweep"), "{}", stderr(&o));
    // Merging into a directory whose results are not among the merged is refused.
    let m = d.join("m");
    assert!(experiment(&b, &m, &[]).status.success());
    let o = run(&[
        "experiment",
        "merge",
        "--out",
        m.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("in none of the merged directories"),
        "{}",
        stderr(&o)
    );
    let o = run(&[
        "experiment",
        "merge",
        "--out",
        m.to_str().unwrap(),
        m.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(csv_rows(&m), 3);
    // A directory a sweep still writes into (its lock held by a live process: this test) is
    // not merged; the lock gone, it is.
    let lock = serde_json::json!({
        "pid": std::process::id(), "host": hostname(), "start": null,
        "command": "ppmlab experiment", "since_unix_s": 0
    });
    std::fs::write(out.join(".ppmlab.lock"), lock.to_string()).unwrap();
    let merged = d.join("merged");
    let args = [
        "experiment",
        "merge",
        "--out",
        merged.to_str().unwrap(),
        out.to_str().unwrap(),
    ];
    let o = run(&args);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("a sweep still writes into it")
            && stderr(&o).contains(&format!("pid {}", std::process::id())),
        "{}",
        stderr(&o)
    );
    std::fs::remove_file(out.join(".ppmlab.lock")).unwrap();
    assert!(run(&args).status.success());
}

/// This host's name, as the lock records it.
fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_default()
}

#[test]
fn an_interrupted_sweep_exits_130_and_keeps_its_rows() {
    let d = temp_dir("sweep-sigint");
    let p = d.join("long.toml");
    std::fs::write(
        &p,
        "scenes = [\"cornell\"]\nresolutions = [\"16x14\"]\nphotons = [2000]\niterations = [200]\nseeds = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]\n",
    )
    .unwrap();
    let out = d.join("out");
    let mut child = Command::new(BIN)
        .arg("experiment")
        .arg(&p)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&out.join("results.csv"), &mut child);
    let o = interrupt(child);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let n = csv_rows(&out);
    assert!((1..20).contains(&n), "{n} rows");
    assert!(String::from_utf8_lossy(&o.stdout).contains("interrupted (rerun with --resume)"));
    assert!(!out.join(".ppmlab.lock").exists());
}

#[test]
fn compare_never_writes_the_error_map_over_an_input() {
    let d = temp_dir("errmap");
    assert!(render(&d.join("a"), 2, &[]).status.success());
    assert!(render(&d.join("b"), 3, &[]).status.success());
    let (a, b) = (d.join("a/render.exr"), d.join("b/render.exr"));
    let a_bytes = std::fs::read(&a).unwrap();
    let b_bytes = std::fs::read(&b).unwrap();
    let link = d.join("link.exr");
    std::os::unix::fs::symlink(&b, &link).unwrap();
    let dotted = d.join("a/../a/render.exr");
    for (map, what) in [
        (a.clone(), "the image A"),
        (b.clone(), "the reference B"),
        (link.clone(), "the reference B"),
        (dotted.clone(), "the image A"),
        (b.clone(), "--variance"),
    ] {
        let mut args = vec![
            "compare".to_string(),
            a.display().to_string(),
            if what == "--variance" {
                a.display().to_string()
            } else {
                b.display().to_string()
            },
            "--error-map".into(),
            map.display().to_string(),
        ];
        if what == "--variance" {
            args.extend(["--variance".into(), b.display().to_string()]);
        }
        let o = Command::new(BIN).args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{map:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("--error-map")
                && stderr(&o).contains(what)
                && stderr(&o).contains("overwrite"),
            "{map:?}: {}",
            stderr(&o)
        );
    }
    assert_eq!(std::fs::read(&a).unwrap(), a_bytes);
    assert_eq!(std::fs::read(&b).unwrap(), b_bytes);
    let map = d.join("map.exr");
    let o = run(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--error-map",
        map.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(map.is_file());
}
