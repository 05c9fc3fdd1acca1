//! `ppmlab gpu-model --pocl-check` and `--device-check` on the OpenCL device (PoCL here): every
//! rung × {object, kmeans, hilbert} × two frozen states gives a row (30 = (2 layout-free + 5
//! layout rungs × 3 layouts) × 2), the agreement line names the points it summarises, and the
//! scatter chart is written.
#![cfg(feature = "opencl")]

mod common;

fn check(flag: &str, profile: &str, summary: &str, chart: &str) {
    let dir = common::temp_dir(flag.trim_start_matches('-'));
    let o = common::run(&[
        "gpu-model",
        "--scene",
        "cornell",
        flag,
        "--profile",
        profile,
        "--width",
        "32",
        "--height",
        "28",
        "--photons",
        "2000",
        "--repeats",
        "1",
        "--chart-dir",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let rows = out
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| rung"))
        .count();
    assert_eq!(rows, 30, "{out}");
    for state in ["| it0 |", "| it2 |"] {
        assert_eq!(out.matches(state).count(), 15, "{state}: {out}");
    }
    assert!(out.contains(summary), "{out}");
    assert!(dir.join(format!("{chart}.png")).exists());
}

#[test]
fn the_pocl_check_fits_on_14_points_and_holds_out_16() {
    if !common::opencl() {
        return;
    }
    check(
        "--pocl-check",
        "gt750m-ddr3",
        "held out (n = 16)",
        "pocl_check",
    );
}

#[test]
fn the_device_check_compares_every_point_with_a_named_profile() {
    if !common::opencl() {
        return;
    }
    check(
        "--device-check",
        "h100",
        "all points (n = 30)",
        "device_check_h100",
    );
}
