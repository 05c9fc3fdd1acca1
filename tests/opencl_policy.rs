//! The OpenCL tests' gate (`common::opencl`) on a machine without a driver: a failure naming the
//! variable under `PPMLAB_REQUIRE_OPENCL=1` or `CI`, a visible skip otherwise. Each case reruns
//! this test binary's `gated_opencl_test` in a subprocess with no ICD registered. Built without the
//! `opencl` feature, the gate skips by choice, naming the feature.

mod common;

use std::process::{Command, Output};

/// An OpenCL test like every other: the subject of the cases below (in the whole suite it runs
/// too, and passes, fails or skips by the suite's own environment).
#[test]
fn gated_opencl_test() {
    if !common::opencl() {
        return;
    }
    println!("RAN: an OpenCL device exists");
}

/// `gated_opencl_test` alone, with no ICD registered and `vars` set (CI and the requirement
/// removed unless `vars` sets them).
fn subject(tag: &str, vars: &[(&str, &str)]) -> (bool, String) {
    let empty = common::empty_icd_dir(tag);
    let mut cmd = Command::new(std::env::current_exe().expect("test binary"));
    cmd.args([
        "gated_opencl_test",
        "--exact",
        "--nocapture",
        "--test-threads=1",
    ])
    .env_remove("CI")
    .env_remove(common::REQUIRE_OPENCL);
    common::without_icd(&mut cmd, &empty);
    for (k, v) in vars {
        cmd.env(k, v);
    }
    let o: Output = cmd.output().expect("the test binary runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.success(), text)
}

#[test]
#[cfg(feature = "opencl")]
fn required_opencl_fails_without_a_device() {
    let (ok, text) = subject("require", &[(common::REQUIRE_OPENCL, "1")]);
    assert!(
        !ok,
        "PPMLAB_REQUIRE_OPENCL=1 without a device should fail:\n{text}"
    );
    assert!(
        text.contains("PPMLAB_REQUIRE_OPENCL=1 makes a missing device a failure")
            && text.contains("pocl-opencl-icd"),
        "the failure names the variable and how to install PoCL:\n{text}"
    );
}

#[test]
#[cfg(feature = "opencl")]
fn ci_fails_without_a_device() {
    for ci in ["true", "1", "yes"] {
        let (ok, text) = subject(&format!("ci-{ci}"), &[("CI", ci)]);
        assert!(!ok, "CI={ci} without a device should fail:\n{text}");
        assert!(
            text.contains(&format!("CI={ci} makes a missing device a failure")),
            "the failure names CI:\n{text}"
        );
    }
}

#[test]
#[cfg(feature = "opencl")]
fn elsewhere_a_missing_device_skips_visibly() {
    for vars in [
        &[][..],
        &[("CI", "false")][..],
        &[("CI", "0")][..],
        &[("CI", "")][..],
        &[(common::REQUIRE_OPENCL, "0")][..],
    ] {
        let (ok, text) = subject("skip", vars);
        assert!(
            ok,
            "{vars:?}: a missing device should skip, not fail:\n{text}"
        );
        assert!(
            text.contains(
                "SKIPPED: no OpenCL device (set PPMLAB_REQUIRE_OPENCL=1 to make this a failure)"
            ) && !text.contains("RAN:"),
            "{vars:?}: the skip is printed:\n{text}"
        );
    }
}

/// Built without the `opencl` feature there is no OpenCL by choice: the gate skips, naming the
/// feature, even where CI or the requirement would turn a missing device into a failure.
#[test]
#[cfg(not(feature = "opencl"))]
fn without_the_feature_the_gate_skips_even_under_ci() {
    for vars in [
        &[("CI", "true")][..],
        &[(common::REQUIRE_OPENCL, "1")][..],
        &[][..],
    ] {
        let (ok, text) = subject("not-built", vars);
        assert!(
            ok,
            "{vars:?}: a build without OpenCL should skip, not fail:\n{text}"
        );
        assert!(
            text.contains("SKIPPED: this build has no OpenCL (cargo feature `opencl` off)")
                && !text.contains("RAN:"),
            "{vars:?}: the skip names the feature:\n{text}"
        );
    }
}
