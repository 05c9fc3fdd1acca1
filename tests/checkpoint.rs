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
        ("--iterations", "20"),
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

    // Shorten the remaining work: rewrite the checkpoint's settings to end soon after, which a
    // user cannot do, to show that resume completes without running 100 000 iterations.
    let mut short = ck.clone();
    short.settings.iterations = ck.iterations_done + 5;
    short.write(&d.join("checkpoint.bin")).unwrap();
    let o = run(&["render", "--resume", d.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(iterations_done(&d), done + 5);
    assert!(Image::read_exr(&d.join("render.exr")).unwrap().is_finite());
}
