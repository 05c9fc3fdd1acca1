//! Checkpoints and resume on the CPU backend: an interrupted and resumed render equals an
//! uninterrupted one bit for bit; corrupt or mismatched checkpoints are refused with a message
//! naming the file; Ctrl-C writes the image so far and a checkpoint that resumes to completion.

mod common;

use common::{run, stderr, temp_dir};
use ppmlab::checkpoint::Checkpoint;
use ppmlab::image::Image;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_ppmlab");

/// Render flags of the test renders: the Cornell box at 16×16.
fn flags(iterations: u32) -> Vec<String> {
    [
        "--backend",
        "cpu",
        "--scene",
        "cornell",
        "--width",
        "16",
        "--height",
        "14",
        "--photons",
        "3000",
        "--alpha",
        "0.7",
        "--seed",
        "7",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(["--iterations".to_string(), iterations.to_string()])
    .collect()
}

fn render(out: &Path, iterations: u32, extra: &[&str]) -> Output {
    let mut args: Vec<String> = vec!["render".into()];
    args.extend(flags(iterations));
    args.extend(["--out".to_string(), out.display().to_string()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    Command::new(BIN)
        .args(&args)
        .output()
        .expect("the ppmlab binary runs")
}

fn iterations_done(dir: &Path) -> u64 {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).unwrap()).unwrap();
    v["iterations_done"].as_u64().unwrap()
}

fn pixels_bits(dir: &Path) -> Vec<[u32; 3]> {
    Image::read_exr(&dir.join("render.exr"))
        .unwrap()
        .data
        .iter()
        .map(|p| p.map(f32::to_bits))
        .collect()
}

#[test]
fn interrupted_and_resumed_equals_uninterrupted_bit_for_bit() {
    let n = 40;
    let full = temp_dir("full");
    let o = render(&full, n, &["--checkpoint-every", "1000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(iterations_done(&full), n as u64);

    // Stopped after 17 iterations as if interrupted (checkpoints every 5 as well).
    let part = temp_dir("part");
    let o = render(&part, n, &["--checkpoint-every", "5", "--stop-after", "17"]);
    assert_eq!(
        o.status.code(),
        Some(130),
        "an interrupted render exits 130: {}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("interrupted after iteration 17 of 40"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    assert_eq!(iterations_done(&part), 17);
    let ck = Checkpoint::read(&part.join("checkpoint.bin")).unwrap();
    assert_eq!(ck.iterations_done, 17);
    assert!(part.join("render.exr").is_file() && part.join("render.png").is_file());

    let o = run(&["render", "--resume", part.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(iterations_done(&part), n as u64);
    assert_eq!(
        pixels_bits(&full),
        pixels_bits(&part),
        "resumed image differs from the uninterrupted one"
    );

    // The hitpoint arrays agree bit for bit too (both runs wrote a final checkpoint).
    let a = Checkpoint::read(&full.join("checkpoint.bin")).unwrap();
    let b = Checkpoint::read(&part.join("checkpoint.bin")).unwrap();
    assert_eq!(a.iterations_done, n);
    assert_eq!(b.iterations_done, n);
    assert!(
        bytemuck::cast_slice::<_, u8>(&a.hitpoints) == bytemuck::cast_slice::<_, u8>(&b.hitpoints),
        "hitpoint states differ"
    );
    assert_eq!(
        b.series.len(),
        n as usize,
        "the stats series spans both sessions"
    );

    // Resuming a second time into another directory, twice interrupted.
    let twice = temp_dir("twice");
    assert_eq!(
        render(&twice, n, &["--stop-after", "9"]).status.code(),
        Some(130)
    );
    let o = Command::new(BIN)
        .args([
            "render",
            "--resume",
            twice.to_str().unwrap(),
            "--stop-after",
            "30",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let other = temp_dir("twice-out");
    let o = run(&[
        "render",
        "--resume",
        twice.to_str().unwrap(),
        "--out",
        other.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(pixels_bits(&full), pixels_bits(&other));
}

#[test]
fn resume_refuses_flags_that_change_the_result() {
    let d = temp_dir("flags");
    assert_eq!(
        render(&d, 10, &["--stop-after", "3"]).status.code(),
        Some(130)
    );
    for (flag, value) in [
        ("--photons", "10"),
        ("--radius", "0.1"),
        ("--gather", "naive"),
        ("--seed", "3"),
        ("--alpha", "0.5"),
        ("--width", "8"),
        ("--scene", "furnace"),
        ("--backend", "cpu"),
    ] {
        let o = run(&["render", "--resume", d.to_str().unwrap(), flag, value]);
        assert_eq!(o.status.code(), Some(2), "{flag}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("--resume") && stderr(&o).contains(flag),
            "{flag}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn corrupt_checkpoint_is_refused() {
    let d = temp_dir("corrupt");
    assert_eq!(
        render(&d, 10, &["--stop-after", "4"]).status.code(),
        Some(130)
    );
    let path = d.join("checkpoint.bin");
    let good = std::fs::read(&path).unwrap();

    // A flipped bit in the hitpoint payload.
    let mut bad = good.clone();
    let i = bad.len() - 100;
    bad[i] ^= 0x10;
    std::fs::write(&path, &bad).unwrap();
    let o = run(&["render", "--resume", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(path.to_str().unwrap()) && stderr(&o).contains("checksum"),
        "{}",
        stderr(&o)
    );

    // Truncated.
    std::fs::write(&path, &good[..good.len() / 2]).unwrap();
    let o = run(&["render", "--resume", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains(path.to_str().unwrap()) && stderr(&o).contains("truncated"),
        "{}",
        stderr(&o)
    );

    // Not a checkpoint at all.
    std::fs::write(&path, b"hello").unwrap();
    let o = run(&["render", "--resume", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains(path.to_str().unwrap()),
        "{}",
        stderr(&o)
    );

    // Restored, it resumes.
    std::fs::write(&path, &good).unwrap();
    let o = run(&["render", "--resume", d.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn mismatched_checkpoint_is_refused() {
    let d = temp_dir("mismatch");
    assert_eq!(
        render(&d, 10, &["--stop-after", "4"]).status.code(),
        Some(130)
    );
    let path = d.join("checkpoint.bin");
    let ck = Checkpoint::read(&path).unwrap();

    // Other size (a valid file whose settings give a different hitpoint count).
    let mut other = ck.clone();
    other.settings.width = 12;
    other.write(&path).unwrap();
    let o = run(&["render", "--resume", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains(path.to_str().unwrap()) && e.contains("hitpoints") && e.contains("12×14"),
        "{e}"
    );

    // Fewer hitpoints than the eye pass gives.
    let mut other = ck.clone();
    other.hitpoints.pop();
    other.write(&path).unwrap();
    let e = stderr(&run(&["render", "--resume", d.to_str().unwrap()]));
    assert!(
        e.contains(path.to_str().unwrap()) && e.contains("hitpoints"),
        "{e}"
    );

    // Another scene under the same settings.
    let mut other = ck.clone();
    other.scene_name = "furnace".into();
    other.write(&path).unwrap();
    let e = stderr(&run(&["render", "--resume", d.to_str().unwrap()]));
    assert!(
        e.contains(path.to_str().unwrap()) && e.contains("furnace"),
        "{e}"
    );

    // Another backend.
    let mut other = ck.clone();
    other.backend = "opencl".into();
    other.write(&path).unwrap();
    let e = stderr(&run(&["render", "--resume", d.to_str().unwrap()]));
    assert!(
        e.contains(path.to_str().unwrap()) && e.contains("backend"),
        "{e}"
    );

    // Settings differing from the run's, through the library.
    let scene = std::sync::Arc::new(ppmlab::scene::file::load_scene("cornell").unwrap());
    let registry = ppmlab::clustering::Registry::with_builtins();
    let s = ppmlab::settings::RenderSettings {
        photons: 1,
        ..ck.settings.clone()
    };
    let e = ppmlab::render::resume(
        scene,
        &s,
        &ppmlab::render::RenderOptions::new(&registry),
        ck.clone(),
        "the.bin",
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("the.bin") && e.contains("--photons 3000"), "{e}");
}

#[test]
fn ctrl_c_writes_the_image_and_a_checkpoint_and_resume_completes() {
    let d = temp_dir("sigint");
    let n = 100_000;
    let mut args: Vec<String> = vec!["render".into()];
    args.extend(flags(n));
    args.extend([
        "--out".to_string(),
        d.display().to_string(),
        "--checkpoint-every".into(),
        "20".into(),
    ]);
    let mut child = Command::new(BIN)
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the loop runs (the first periodic checkpoint), then a little more.
    let t = Instant::now();
    while !d.join("checkpoint.bin").exists() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "no checkpoint appeared"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the render ended early"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(1000));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let done = iterations_done(&d);
    assert!(done >= 20 && done < n as u64, "{done}");
    assert!(d.join("render.png").is_file() && d.join("render.exr").is_file());
    let ck = Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
    assert_eq!(
        ck.iterations_done as u64, done,
        "the checkpoint holds the last iteration done"
    );
    assert!(
        stderr(&o).contains(&format!("interrupted after iteration {done} of {n}")),
        "{}",
        stderr(&o)
    );

    // Shorten the remaining work with --iterations (any number above the iterations done), to
    // show that resume completes without running 100 000 iterations.
    let o = run(&[
        "render",
        "--resume",
        d.to_str().unwrap(),
        "--iterations",
        &(done + 5).to_string(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(iterations_done(&d), done + 5);
    assert!(Image::read_exr(&d.join("render.exr")).unwrap().is_finite());
}

fn stats(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).unwrap()).unwrap()
}

fn resume(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["render", "--resume", dir.to_str().unwrap()];
    args.extend(extra);
    run(&args)
}

/// `--resume DIR --iterations N` extends a finished render (kept by the final checkpoint every
/// render writes) or an interrupted one to N iterations, bit for bit what an uninterrupted
/// N-iteration render gives; the stats series spans every session.
#[test]
fn resume_extends_finished_and_interrupted_renders_bit_for_bit() {
    let n = 40;
    let full = temp_dir("ext-full");
    let o = render(&full, n, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = pixels_bits(&full);

    // Case 1: finished at 25, extended to 40.
    let a = temp_dir("ext-finished");
    assert!(render(&a, 25, &[]).status.success());
    let ck = Checkpoint::read(&a.join("checkpoint.bin")).unwrap();
    assert!(
        ck.is_finished() && ck.iterations_done == 25,
        "a final checkpoint is kept"
    );
    let o = resume(&a, &["--iterations", "40"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(pixels_bits(&a), want, "finished 25 extended to 40");
    let st = stats(&a);
    assert_eq!(st["iterations_done"], 40);
    assert_eq!(
        st["settings"]["iterations"], 40,
        "stats.json records what ran"
    );
    assert_eq!(
        st["series"].as_array().unwrap().len(),
        40,
        "the series spans both sessions"
    );

    // Case 2: interrupted at 17 of 25, extended to 40.
    let b = temp_dir("ext-interrupted");
    assert_eq!(
        render(&b, 25, &["--stop-after", "17"]).status.code(),
        Some(130)
    );
    let o = resume(&b, &["--iterations", "40"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        pixels_bits(&b),
        want,
        "interrupted at 17 of 25, extended to 40"
    );
    assert_eq!(stats(&b)["series"].as_array().unwrap().len(), 40);

    // Case 3: extended twice, 25 → 32 → 40, the second time into another directory.
    let c = temp_dir("ext-twice");
    assert!(render(&c, 25, &[]).status.success());
    assert!(resume(&c, &["--iterations", "32"]).status.success());
    assert_eq!(
        Checkpoint::read(&c.join("checkpoint.bin"))
            .unwrap()
            .iterations_done,
        32
    );
    let c2 = temp_dir("ext-twice-out");
    let o = resume(&c, &["--iterations", "40", "--out", c2.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(pixels_bits(&c2), want, "25 → 32 → 40");
    assert_eq!(stats(&c2)["series"].as_array().unwrap().len(), 40);

    // Case 4: with --checkpoint-every (the loop's own final checkpoint) the same.
    let e = temp_dir("ext-every");
    assert!(render(&e, 25, &["--checkpoint-every", "10"])
        .status
        .success());
    assert!(resume(&e, &["--iterations", "40"]).status.success());
    assert_eq!(pixels_bits(&e), want, "with --checkpoint-every");

    // --no-final-checkpoint keeps no state: nothing to extend, and it says so.
    let f = temp_dir("ext-none");
    assert!(render(&f, 25, &["--no-final-checkpoint"]).status.success());
    assert!(!f.join("checkpoint.bin").exists());
    let o = resume(&f, &["--iterations", "40"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("cannot read the checkpoint"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn resume_refuses_going_back_and_finished_renders_without_more_iterations() {
    let d = temp_dir("ext-bad");
    assert!(render(&d, 12, &[]).status.success());
    for (extra, needles) in [
        (
            &["--iterations", "12"][..],
            &["--iterations 12", "12 iterations done", "more than 12"][..],
        ),
        (
            &["--iterations", "5"][..],
            &["--iterations 5", "more than 12"][..],
        ),
        (&[][..], &["finished (12 of 12", "--iterations N"][..]),
    ] {
        let o = resume(&d, extra);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {}", stderr(&o));
        for n in needles {
            assert!(stderr(&o).contains(n), "{extra:?}: {}", stderr(&o));
        }
    }
    // Interrupted at 7 of 12: --iterations below 7 is refused, 9 (below the original 12) is a
    // valid target.
    let i = temp_dir("ext-down");
    assert_eq!(
        render(&i, 12, &["--stop-after", "7"]).status.code(),
        Some(130)
    );
    let o = resume(&i, &["--iterations", "6"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let o = resume(&i, &["--iterations", "9"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let direct = temp_dir("ext-down-direct");
    assert!(render(&direct, 9, &[]).status.success());
    assert_eq!(pixels_bits(&i), pixels_bits(&direct));
}

#[test]
fn snapshots_at_iterations_already_done_are_named_in_a_warning() {
    let d = temp_dir("ext-snap");
    assert!(render(&d, 10, &[]).status.success());
    let o = resume(&d, &["--iterations", "16", "--snapshots", "4,10,12,16"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("warning: --snapshots 4,10:") && e.contains("already holds 10 iterations"),
        "{e}"
    );
    for (k, written) in [(4, false), (10, false), (12, true), (16, true)] {
        assert_eq!(
            d.join(format!("snapshot_{k:05}.exr")).exists(),
            written,
            "snapshot {k}"
        );
    }
    // Stored snapshots past a lower target are dropped with a warning, not an error.
    let i = temp_dir("ext-snap-down");
    assert_eq!(
        render(&i, 20, &["--snapshots", "5,15", "--stop-after", "8"])
            .status
            .code(),
        Some(130)
    );
    let o = resume(&i, &["--iterations", "12"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("snapshots 15 lie past --iterations 12"),
        "{}",
        stderr(&o)
    );
}

/// A small file scene: a floor and an area light (s.obj, s.mtl) seen by a camera (s.toml),
/// optionally with a point light.
fn file_scene(dir: &Path, ke: &str, light_y: &str, fov: &str, point_power: Option<&str>) {
    let obj = format!(
        "mtllib s.mtl\no floor\nusemtl white\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nf 1 3 2\nf 1 4 3\n\
         o light\nusemtl light\nv -0.2 {light_y} -0.2\nv 0.2 {light_y} -0.2\nv 0.2 {light_y} 0.2\nv -0.2 {light_y} 0.2\nf 5 6 7\nf 5 7 8\n"
    );
    std::fs::write(dir.join("s.obj"), obj).unwrap();
    std::fs::write(
        dir.join("s.mtl"),
        format!("newmtl white\nKd 0.7 0.7 0.7\nnewmtl light\nKd 0 0 0\nKe {ke}\n"),
    )
    .unwrap();
    let mut toml = format!(
        "obj = \"s.obj\"\n[camera]\neye = [0, 1.5, -2.5]\nlook_at = [0, 0, 0]\nfov = {fov}\n"
    );
    if let Some(p) = point_power {
        toml += &format!("[[point_light]]\nposition = [0.5, 0.8, 0]\npower = [{p}, {p}, {p}]\n");
    }
    std::fs::write(dir.join("s.toml"), toml).unwrap();
}

/// A scene file's variable parts: the emitter's Ke, the area light's height, the camera's fov,
/// a point light's power (None: no point light).
type SceneParts<'a> = (&'a str, &'a str, &'a str, Option<&'a str>);

/// A resume whose scene changed since the checkpoint is refused, saying which parts changed;
/// the scene restored, it resumes.
#[test]
fn resume_refuses_a_changed_scene_naming_what_changed() {
    let base = ("10 10 10", "0.9", "45", Some("3"));
    let cases: [(&str, SceneParts, &str); 5] = [
        (
            "emitter Ke",
            ("20 10 10", "0.9", "45", Some("3")),
            "(changed: materials, lights)",
        ),
        (
            "light moved",
            ("10 10 10", "0.8", "45", Some("3")),
            "(changed: geometry)",
        ),
        (
            "camera fov",
            ("10 10 10", "0.9", "50", Some("3")),
            "(changed: camera)",
        ),
        (
            "point light power",
            ("10 10 10", "0.9", "45", Some("6")),
            "(changed: lights)",
        ),
        (
            "point light removed",
            ("10 10 10", "0.9", "45", None),
            "(changed: lights)",
        ),
    ];
    for (what, changed, needle) in cases {
        let d = temp_dir("fingerprint");
        let (ke, y, fov, p) = base;
        file_scene(&d, ke, y, fov, p);
        let scene = d.join("s.toml");
        let out = d.join("out");
        let o = run(&[
            "render",
            "--backend",
            "cpu",
            "--scene",
            scene.to_str().unwrap(),
            "--width",
            "12",
            "--height",
            "10",
            "--photons",
            "500",
            "--iterations",
            "6",
            "--stop-after",
            "2",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(130), "{what}: {}", stderr(&o));
        let (ke, y, fov, p) = changed;
        file_scene(&d, ke, y, fov, p);
        let o = resume(&out, &[]);
        assert_eq!(o.status.code(), Some(1), "{what}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("checkpoint.bin")
                && e.contains("changed since the checkpoint")
                && e.contains(needle),
            "{what}: {e}"
        );
        let (ke, y, fov, p) = base;
        file_scene(&d, ke, y, fov, p);
        let o = resume(&out, &[]);
        assert!(o.status.success(), "{what}, restored: {}", stderr(&o));
    }
}

/// A checkpoint of the older format (version 1) gets a clear error naming both versions.
#[test]
fn an_older_checkpoint_format_is_refused_naming_both_versions() {
    let d = temp_dir("oldformat");
    assert_eq!(
        render(&d, 10, &["--stop-after", "3"]).status.code(),
        Some(130)
    );
    let path = d.join("checkpoint.bin");
    let mut b = std::fs::read(&path).unwrap();
    b[8..12].copy_from_slice(&1u32.to_le_bytes());
    std::fs::write(&path, &b).unwrap();
    let o = resume(&d, &[]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("format version 1")
            && e.contains(&format!(
                "reads format version {}",
                ppmlab::checkpoint::FORMAT_VERSION
            ))
            && e.contains("older"),
        "{e}"
    );
}
