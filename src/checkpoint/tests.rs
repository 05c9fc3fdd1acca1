//! Unit tests of the checkpoint container, format and checks.

use super::format::PREFIX;
use super::*;

fn sample() -> Checkpoint {
    let mut h = Hitpoint {
        pos_r2: [1.0, 2.0, 3.0, 0.25],
        normal_n: [0.0, 1.0, 0.0, 3.5],
        tau: [0.1, 0.2, 0.3],
        ..Default::default()
    };
    h.set_pixel(7, true);
    let mut hitpoints = vec![h];
    h.set_pixel(9, true);
    hitpoints.push(h);
    Checkpoint {
        settings: RenderSettings {
            width: 4,
            height: 4,
            iterations: 10,
            ..Default::default()
        },
        scene_name: "cornell".into(),
        backend: "cpu".into(),
        iterations_done: 3,
        initial_radius: 0.5,
        hitpoints,
        series: vec![
            IterationTimes {
                photon_ms: 1.0,
                sort_ms: 2.0,
                gather_ms: 3.0,
                photons_stored: 4,
                counts: None
            };
            3
        ],
        wall_s: 1.5,
        fingerprint: SceneFingerprint {
            geometry: 1,
            materials: 2,
            lights: 3,
            camera: 4,
        },
    }
}

#[test]
fn round_trip() {
    let c = sample();
    let back = Checkpoint::from_bytes(&c.to_bytes().unwrap(), "x").unwrap();
    assert_eq!(back.hitpoints, c.hitpoints);
    assert_eq!(back.iterations_done, 3);
    assert_eq!(back.series.len(), 3);
    assert_eq!(back.settings.gather, c.settings.gather);
    c.check_settings(&back.settings, "x").unwrap();
}

#[test]
fn corruption_and_truncation_are_refused() {
    let bytes = sample().to_bytes().unwrap();
    for i in [0, 9, 13, 20, 26, PREFIX + 3, bytes.len() - 1] {
        let mut b = bytes.clone();
        b[i] ^= 0x40;
        assert!(Checkpoint::from_bytes(&b, "f.bin")
            .unwrap_err()
            .to_string()
            .contains("f.bin"));
    }
    for n in [0, 10, PREFIX, bytes.len() - 1] {
        let e = Checkpoint::from_bytes(&bytes[..n], "f.bin")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("f.bin") && (e.contains("truncated") || e.contains("corrupt")),
            "{e}"
        );
    }
}

#[test]
fn other_settings_are_refused() {
    let c = sample();
    let s = RenderSettings {
        photons: 5,
        ..c.settings.clone()
    };
    let e = c.check_settings(&s, "f.bin").unwrap_err().to_string();
    assert!(e.contains("--photons"), "{e}");
}

#[test]
fn other_format_versions_name_both_versions() {
    let bytes = sample().to_bytes().unwrap();
    for (v, age) in [(1u32, "older"), (FORMAT_VERSION + 1, "newer")] {
        let mut b = bytes.clone();
        b[8..12].copy_from_slice(&v.to_le_bytes());
        let e = Checkpoint::from_bytes(&b, "f.bin").unwrap_err().to_string();
        assert!(
            e.contains("f.bin")
                && e.contains(&format!("format version {v}"))
                && e.contains(&format!("reads format version {FORMAT_VERSION}"))
                && e.contains(age)
                && e.contains(&format!("written by ppmlab {}", env!("CARGO_PKG_VERSION"))),
            "{e}"
        );
    }
}

#[test]
fn status_reads_the_header_alone() {
    let d = std::env::temp_dir().join(format!("ppmlab-ck-status-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(FILE_NAME);
    let _ = std::fs::remove_file(&p);
    assert_eq!(Checkpoint::status(&p).unwrap(), None, "no file");
    let mut c = sample();
    c.write(&p).unwrap();
    let st = Checkpoint::status(&p).unwrap().unwrap();
    assert_eq!((st.iterations_done, st.iterations), (3, 10));
    assert!(!st.is_finished() && !c.is_finished());
    c.iterations_done = 10;
    c.write(&p).unwrap();
    assert!(Checkpoint::status(&p).unwrap().unwrap().is_finished() && c.is_finished());
    let mut b = c.to_bytes().unwrap();
    b[8..12].copy_from_slice(&1u32.to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    let e = Checkpoint::status(&p).unwrap_err().to_string();
    assert!(e.contains("format version 1"), "{e}");
    std::fs::write(&p, b"PPMLAB").unwrap();
    assert!(Checkpoint::status(&p).is_err());
    std::fs::write(
        &p,
        b"not a checkpoint at all, but long enough to hold a prefix",
    )
    .unwrap();
    assert!(Checkpoint::status(&p)
        .unwrap_err()
        .to_string()
        .contains("magic"));
}

#[test]
fn scene_changes_and_going_back_are_refused() {
    let c = sample();
    c.check_scene(&c.fingerprint, "f.bin").unwrap();
    let mut other = c.fingerprint;
    other.lights ^= 1;
    other.camera ^= 1;
    let e = c.check_scene(&other, "f.bin").unwrap_err().to_string();
    assert!(e.contains("f.bin") && e.contains("lights, camera"), "{e}");
    c.check_extension(3, "f.bin").unwrap();
    c.check_extension(50, "f.bin").unwrap();
    let e = c.check_extension(2, "f.bin").unwrap_err().to_string();
    assert!(e.contains("--iterations 2") && e.contains("3"), "{e}");
    let more = RenderSettings {
        iterations: 50,
        ..c.settings.clone()
    };
    c.check_settings(&more, "f.bin").unwrap();
}
