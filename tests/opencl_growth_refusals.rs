//! The device-memory checks made after setup, when a pass shows it needs more than planned, refuse
//! with an error naming the flag and what was expected — never a panic or an abort: grid-adaptive
//! growing its sort ranges (300k paths at R = 0.5 on `cornell` need 2 198 388 cells where
//! 1 200 000 were planned), and scatter listing its hitpoints. On a CPU device (PoCL) the
//! buffers may take 64 % of PPMLAB_MEMORY_LIMIT, so a limit inside each check's window reaches
//! exactly that check. Windows measured with the code of 0ed4143 (photon slots of half the size; release
//! build; the sizes do not depend on the profile): grid-adaptive's range growth refused from
//! 106M to 111M (below, the photon buffers' growth refuses first; from 112M the render fits),
//! scatter's listing from 65M to 73M (from 74M it fits).
#![cfg(feature = "opencl")]

mod common;

/// Renders with `args` under PPMLAB_MEMORY_LIMIT=`limit`; returns the output.
fn render(limit: &str, args: &[&str]) -> std::process::Output {
    let d = common::temp_dir("growth-refusal");
    let out = d.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ppmlab"))
        .args(["render", "--backend", "opencl", "--scene", "cornell"])
        .args([
            "--iterations",
            "1",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .args(args)
        .env("PPMLAB_MEMORY_LIMIT", limit)
        .output()
        .expect("ppmlab runs");
    let _ = std::fs::remove_dir_all(&d);
    o
}

fn refused(o: &std::process::Output, needles: &[&str]) {
    let e = common::stderr(o);
    assert!(!o.status.success(), "the render should be refused:\n{e}");
    assert!(!e.contains("panicked"), "a panic, not a refusal:\n{e}");
    for n in needles {
        assert!(e.contains(n), "expected {n:?} in:\n{e}");
    }
}

#[test]
fn grid_adaptive_range_growth_past_the_budget_is_refused() {
    if !common::opencl() || !common::cpu_device() {
        return;
    }
    let args = [
        "--gather",
        "grid-adaptive",
        "--photons",
        "300000",
        "--radius",
        "0.5",
        "--width",
        "64",
        "--height",
        "56",
    ];
    refused(
        &render("108M", &args),
        &[
            "--photons 300000: grid-adaptive's 2198388 cells need",
            "PPMLAB_MEMORY_LIMIT=108M",
            "expected fewer --photons or a larger --cell-radii",
        ],
    );
    assert!(render("160M", &args).status.success(), "160M should fit");
}

#[test]
fn scatter_listing_past_the_budget_is_refused() {
    if !common::opencl() || !common::cpu_device() {
        return;
    }
    let args = ["--gather", "scatter", "--width", "320", "--height", "280"];
    refused(
        &render("70M", &args),
        &[
            "--cell-radii 1: scatter's hitpoint grid (",
            "PPMLAB_MEMORY_LIMIT=70M",
            "expected a larger --cell-radii or fewer pixels",
        ],
    );
    assert!(render("120M", &args).status.success(), "120M should fit");
}
