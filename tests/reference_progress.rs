//! `ppmlab reference` with a huge --spp: it prints an estimate, and Ctrl-C (SIGINT) writes the
//! paths traced so far and exits 130. Passes add up to the bits of one pass.

mod common;

use ppmlab::reference::{render_with_variance, Accumulator};
use ppmlab::scene::file::load_scene;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

#[test]
fn passes_give_the_bits_of_one_pass() {
    let scene = load_scene("cornell").unwrap();
    let (img, var) = render_with_variance(&scene, 12, 10, 7, 3);
    let mut acc = Accumulator::new(12, 10, 3);
    for k in [1, 2, 4] {
        acc.add(&scene, k);
    }
    assert_eq!(acc.done(), 7);
    let (a, v) = acc.images();
    assert_eq!(a.data, img.data);
    assert_eq!(v.data, var.data);
}

#[test]
fn a_huge_spp_shows_an_estimate_and_ctrl_c_writes_what_is_done() {
    let d = common::temp_dir("reference-ctrl-c");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ppmlab"))
        .args([
            "reference",
            "--spp",
            "4294967295",
            "--width",
            "4",
            "--height",
            "4",
        ])
        .arg("--out")
        .arg(&d)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    // The estimate comes after the first pass (1 spp of 16 pixels).
    err.read_line(&mut line).unwrap();
    assert!(
        line.starts_with("reference: ") && line.contains("4294967295 spp will take about"),
        "{line}"
    );
    // SAFETY: sending a signal to our own child process.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(130), "{stdout}\n{rest}");
    assert!(
        rest.contains("interrupted after ") && rest.contains(" of 4294967295 spp"),
        "{rest}"
    );
    assert!(!rest.contains("panicked"), "{rest}");
    for f in ["reference.exr", "reference.png", "reference_variance.exr"] {
        assert!(d.join(f).is_file(), "{f} not written");
    }
    let img = ppmlab::image::Image::read_exr(&d.join("reference.exr")).unwrap();
    assert!(
        img.data.iter().any(|p| p[0] > 0.0),
        "an image of paths, not zeros"
    );
}
