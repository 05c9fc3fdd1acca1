//! Helpers of the input tests (scene_inputs, value_limits, memory_limits): fixtures of a small
//! lit floor, the CLI at a tiny size on the CPU backend, and assertions that a run failed
//! cleanly (exit 1 or 2, no panic, no abort) or succeeded with warnings, naming what it must.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Two materials: a white diffuse floor and an emitter.
pub const MTL: &str = "newmtl white\nKd 0.7 0.7 0.7\nnewmtl light\nKd 0 0 0\nKe 10 10 10\n";

/// A floor quad in z = 0 facing +z and a small emitter above it facing it, preceded by
/// `mtllib {mtllib}`.
pub fn obj_text(mtllib: &str) -> String {
    format!(
        "mtllib {mtllib}\no floor\nusemtl white\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n\
         o light\nusemtl light\nv -0.2 -0.2 1\nv -0.2 0.2 1\nv 0.2 0.2 1\nv 0.2 -0.2 1\nf 5 6 7\nf 5 7 8\n"
    )
}

/// A fresh directory under the system temp dir, unique per process and call.
pub fn temp_dir(tag: &str) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "ppmlab-inputs-{}-{tag}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes files (bytes) into a fresh dir and returns it.
pub fn fixture(tag: &str, files: &[(&str, &[u8])]) -> PathBuf {
    let d = temp_dir(tag);
    for (name, bytes) in files {
        std::fs::write(d.join(name), bytes).unwrap();
    }
    d
}

/// `ppmlab ARGS` with extra environment variables.
pub fn run_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ppmlab"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("the ppmlab binary runs")
}

/// `ppmlab render --backend cpu` of `scene` at 8×8 with 200 photons and 2 iterations (each
/// overridable in `extra`), into `out`.
pub fn render(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    render_env(scene, out, extra, &[])
}

/// [`render`] with environment variables.
pub fn render_env(scene: &Path, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let (scene, out) = (scene.to_str().unwrap(), out.to_str().unwrap());
    let mut args = vec!["render", "--scene", scene, "--out", out];
    for (flag, value) in [
        ("--backend", "cpu"),
        ("--width", "8"),
        ("--height", "8"),
        ("--photons", "200"),
        ("--iterations", "2"),
    ] {
        if !extra.contains(&flag) {
            args.extend([flag, value]);
        }
    }
    args.extend(extra);
    run_env(&args, env)
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Asserts a clean failure (exit 1 or a usage error 2: no panic, no signal) whose stderr holds
/// every needle; returns stderr.
#[track_caller]
pub fn fails(o: &Output, needles: &[&str]) -> String {
    let (out, err) = text(o);
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "expected exit 1 or 2, got {:?}\nstdout: {out}\nstderr: {err}",
        o.status
    );
    assert!(!err.contains("panicked"), "panicked:\n{err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}:\n{err}");
    }
    err
}

/// Asserts success whose stderr holds every needle (in warnings); returns stderr.
#[track_caller]
pub fn warns(o: &Output, needles: &[&str]) -> String {
    let (out, err) = text(o);
    assert!(
        o.status.success(),
        "expected success, got {:?}\nstdout: {out}\nstderr: {err}",
        o.status
    );
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}:\n{err}");
    }
    err
}

/// Asserts success with no warning at all; returns stderr.
#[track_caller]
pub fn quiet(o: &Output) -> String {
    let err = warns(o, &[]);
    assert!(!err.contains("warning:"), "unexpected warning:\n{err}");
    err
}
