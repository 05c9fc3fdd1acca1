//! GPU profiles: every shipped profile (profiles/ at the repository root) loads and prices a
//! launch; a bad profile is refused with the file and the key named.

use ppmlab_clustering::gpu_model::{GpuProfile, ProfileError, ProfileKind};
use std::path::PathBuf;

fn shipped_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../profiles")
}

#[test]
fn every_shipped_profile_loads() {
    let dirs = [shipped_dir()];
    let names = GpuProfile::names(&dirs);
    for want in [
        "gt750m-ddr3",
        "gt750m-gddr5",
        "rtx3060",
        "rtx4090",
        "h100",
        "h200",
        "pocl",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "{want} not shipped: {names:?}"
        );
    }
    for n in &names {
        let p = GpuProfile::find(n, &dirs).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(&p.name, n, "the name inside {n}.toml");
        assert!(!p.source.trim().is_empty(), "{n} cites no source");
        match p.kind {
            ProfileKind::Gpu => {
                assert!(p.memory.is_some() && p.limits.is_some());
            }
            ProfileKind::CpuSimd => assert!(p.cpu.is_some()),
        }
    }
}

const GOOD: &str = r#"
name = "t"
description = "test"
kind = "gpu"
source = "made up"

[compute]
units = 2
lanes_per_unit = 192
simd_width = 32
clock_mhz = 967.0
alu_latency_cycles = 9.0

[memory]
bandwidth_gbs = 32.0
dram_latency_cycles = 300.0
cache_latency_cycles = 200.0
cache_bytes = 262144
departure_delay_coalesced = 4.0
departure_delay_uncoalesced = 10.0

[limits]
local_memory_bytes = 49152
registers = 65536
registers_per_thread = 32
max_warps = 64
max_blocks = 16
max_threads = 2048

[costs]
test_cycles_builtin = 30.0
test_cycles_manual = 10.0
"#;

fn refused(text: &str) -> String {
    let e = GpuProfile::from_toml(text, "bad.toml").expect_err("must be refused");
    e.to_string()
}

#[test]
fn the_test_profile_is_good() {
    let p = GpuProfile::from_toml(GOOD, "good.toml").unwrap();
    assert_eq!(p.compute.lanes_per_unit, 192);
}

#[test]
fn a_missing_key_is_named() {
    let e = refused(&GOOD.replace("lanes_per_unit = 192\n", ""));
    assert!(
        e.starts_with("bad.toml:") && e.contains("lanes_per_unit"),
        "{e}"
    );
    let e = refused(&GOOD.replace("[memory]", "[memory_typo]"));
    assert!(e.contains("bad.toml") && e.contains("memory_typo"), "{e}");
}

#[test]
fn zero_lanes_are_refused() {
    let e = refused(&GOOD.replace("lanes_per_unit = 192", "lanes_per_unit = 0"));
    assert!(
        e.contains("bad.toml") && e.contains("compute.lanes_per_unit") && e.contains("positive"),
        "{e}"
    );
}

#[test]
fn negative_bandwidth_is_refused() {
    let e = refused(&GOOD.replace("bandwidth_gbs = 32.0", "bandwidth_gbs = -5.0"));
    assert!(
        e.contains("bad.toml") && e.contains("memory.bandwidth_gbs") && e.contains("-5"),
        "{e}"
    );
}

#[test]
fn an_unknown_key_is_refused() {
    let e = refused(&GOOD.replace("simd_width = 32", "simd_width = 32\nwarp_sise = 32"));
    assert!(e.contains("bad.toml") && e.contains("warp_sise"), "{e}");
}

#[test]
fn a_gpu_profile_needs_its_memory_section() {
    let i = GOOD.find("[memory]").unwrap();
    let j = GOOD.find("[limits]").unwrap();
    let text = format!("{}{}", &GOOD[..i], &GOOD[j..]);
    match GpuProfile::from_toml(&text, "bad.toml") {
        Err(ProfileError::Missing { file, key, .. }) => {
            assert_eq!((file.as_str(), key.as_str()), ("bad.toml", "memory"))
        }
        other => panic!("expected a missing [memory], got {other:?}"),
    }
}

#[test]
fn an_unreadable_file_and_an_unknown_name_are_errors() {
    let e = GpuProfile::load(std::path::Path::new("/nonexistent/x.toml")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/x.toml"), "{e}");
    let e = GpuProfile::find("no-such-gpu", &[shipped_dir()]).unwrap_err();
    assert!(
        e.to_string().contains("no-such-gpu") && e.to_string().contains("h100"),
        "{e}"
    );
}
