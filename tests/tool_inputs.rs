//! The tools answer odd input: `compare` with NaN or infinite pixels and bad variances, empty
//! experiment specs, a results.csv row cut inside its last column, `--run-timeout NaN`,
//! `partition` given render-only flags, `render --quiet`, `devices --json`.

mod common;

use common::{run, stderr, temp_dir};
use ppmlab::image::Image;
use std::path::{Path, PathBuf};

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A 4×3 image with value `v` everywhere, then `set` pixels (x, y, rgb) written to `dir/name`.
fn exr(dir: &Path, name: &str, v: f32, set: &[(u32, u32, [f32; 3])]) -> PathBuf {
    let mut img = Image {
        width: 4,
        height: 3,
        data: vec![[v; 3]; 12],
    };
    for &(x, y, p) in set {
        img.data[(y * 4 + x) as usize] = p;
    }
    let p = dir.join(name);
    img.write_exr(&p).unwrap();
    p
}

fn compare(args: &[&Path], flags: &[&str]) -> std::process::Output {
    let mut a: Vec<String> = vec!["compare".into()];
    a.extend(args.iter().map(|p| p.display().to_string()));
    a.extend(flags.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = a.iter().map(String::as_str).collect();
    run(&refs)
}

#[test]
fn compare_counts_non_finite_pixels_and_fails_unless_asked_to_ignore_them() {
    let d = temp_dir("cmp-nan");
    let good = exr(&d, "good.exr", 0.5, &[]);
    let ref_ = exr(&d, "ref.exr", 0.4, &[]);
    let nan = exr(&d, "nan.exr", 0.5, &[(2, 1, [f32::NAN, 0.5, 0.5])]);
    let inf = exr(&d, "inf.exr", 0.5, &[(0, 0, [0.5, f32::INFINITY, 0.5])]);
    let ninf_ref = exr(
        &d,
        "ninf.exr",
        0.4,
        &[(3, 2, [0.4, 0.4, f32::NEG_INFINITY])],
    );
    // Each case: the image, the reference, what stderr names.
    let cases: [(&Path, &Path, &[&str]); 4] = [
        (
            &nan,
            &ref_,
            &["nan.exr: 1 of 12 pixels are NaN or infinite (the first at x 2, y 1)"],
        ),
        (&inf, &ref_, &["inf.exr: 1 of 12 pixels", "x 0, y 0"]),
        (&good, &ninf_ref, &["ninf.exr: 1 of 12 pixels", "x 3, y 2"]),
        (&inf, &ninf_ref, &["inf.exr: 1 of 12", "ninf.exr: 1 of 12"]),
    ];
    for (a, b, needles) in cases {
        for json in [false, true] {
            let flags: &[&str] = if json { &["--json"] } else { &[] };
            let o = compare(&[a, b], flags);
            assert_eq!(o.status.code(), Some(1), "{a:?} {b:?}: {}", stderr(&o));
            for n in needles.iter().chain(&["--ignore-non-finite"]) {
                assert!(stderr(&o).contains(n), "{a:?} {b:?}: {}", stderr(&o));
            }
            assert!(stdout(&o).is_empty(), "no metrics printed: {}", stdout(&o));
        }
    }
    // Asked to ignore them: the other pixels are compared, the counts reported, no null.
    let o = compare(&[&inf, &ninf_ref], &["--ignore-non-finite", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: --ignore-non-finite"),
        "{}",
        stderr(&o)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["pixels_compared"], 10);
    assert_eq!(v["pixels_skipped"], 2);
    assert_eq!(
        (
            v["non_finite_pixels_a"].as_u64(),
            v["non_finite_pixels_b"].as_u64()
        ),
        (Some(1), Some(1))
    );
    for (k, x) in v.as_object().unwrap() {
        assert!(
            x.is_number(),
            "{k} is {x}: JSON holds no null or text metric"
        );
    }
    // 0.5 against 0.4 on every compared pixel: RMSE 0.1 (f32 rounding: within 1e-6).
    assert!((v["rmse"].as_f64().unwrap() - 0.1).abs() < 1e-6, "{v}");
    let o = compare(&[&nan, &ref_], &["--ignore-non-finite"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("pixels_skipped 1"), "{}", stdout(&o));
    // Nothing finite left: an error, not NaN.
    let all = exr(&d, "all.exr", f32::NAN, &[]);
    let o = compare(&[&all, &ref_], &["--ignore-non-finite", "--json"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no pixel is finite"), "{}", stderr(&o));
}

#[test]
fn compare_refuses_negative_or_non_finite_variances() {
    let d = temp_dir("cmp-var");
    let a = exr(&d, "a.exr", 0.5, &[]);
    let b = exr(&d, "b.exr", 0.4, &[]);
    for (name, bad) in [("neg", -1e-3), ("nan", f32::NAN), ("inf", f32::INFINITY)] {
        let v = exr(
            &d,
            &format!("var-{name}.exr"),
            0.001,
            &[(1, 2, [0.001, bad, 0.001])],
        );
        for extra in [&[][..], &["--ignore-non-finite"][..]] {
            let mut flags = vec!["--variance", v.to_str().unwrap()];
            flags.extend(extra);
            let o = compare(&[&a, &b], &flags);
            assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
            let e = stderr(&o);
            assert!(
                e.contains("--variance")
                    && e.contains("1 pixel(s) with a negative, NaN or infinite value")
                    && e.contains("x 1, y 2")
                    && e.contains("≥ 0"),
                "{name}: {e}"
            );
        }
    }
    let v = exr(&d, "var.exr", 0.0004, &[]);
    let o = compare(&[&a, &b], &["--variance", v.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(
        j["reference_noise_rmse"].is_number() && j["corrected_rmse"].is_number(),
        "{j}"
    );
    // Without --variance the noise metrics are absent, not null.
    let o = compare(&[&a, &b], &["--json"]);
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(
        j.get("reference_noise_rmse").is_none() && j.get("corrected_rmse").is_none(),
        "{j}"
    );
}

fn experiment(spec: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut a = vec![
        "experiment".to_string(),
        spec.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--quiet".into(),
    ];
    a.extend(extra.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = a.iter().map(String::as_str).collect();
    run(&refs)
}

#[test]
fn empty_specs_and_empty_axes_are_refused_and_write_nothing() {
    let d = temp_dir("spec-empty");
    for (text, needle) in [
        ("", "sets no axis"),
        (
            "# only a comment\ndescription = \"nothing\"\n",
            "sets no axis",
        ),
        ("scenes = []\n", "'scenes' in the spec is empty"),
        (
            "scenes = [\"cornell\"]\nphotons = []\n",
            "'photons' in the spec is empty",
        ),
        (
            "scenes = [\"cornell\"]\n[[group]]\nlabel = \"g\"\npartitioners = []\n",
            "'partitioners' in [[group]] #1 'g' is empty",
        ),
        (
            "scenes = [\"cornell\"]\n[quick]\nalphas = []\n",
            "'alphas' in [quick] is empty",
        ),
    ] {
        let spec = d.join("s.toml");
        std::fs::write(&spec, text).unwrap();
        let out = d.join("out");
        let o = experiment(&spec, &out, &[]);
        assert_eq!(o.status.code(), Some(1), "{text:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(needle) && stderr(&o).contains("s.toml"),
            "{text:?}: {}",
            stderr(&o)
        );
        assert!(!stdout(&o).contains("wrote"), "{text:?}: {}", stdout(&o));
        assert!(!out.join("results.csv").exists(), "{text:?}");
    }
}

#[test]
fn run_timeout_must_be_a_positive_finite_number() {
    let d = temp_dir("timeout");
    let spec = d.join("s.toml");
    std::fs::write(
        &spec,
        "scenes = [\"cornell\"]\nresolutions = [\"8x8\"]\nphotons = [100]\niterations = [1]\n",
    )
    .unwrap();
    for v in ["NaN", "nan", "inf", "-1", "0", "-inf"] {
        // `--run-timeout=V`: clap takes "-inf" for a flag when given as a separate word.
        let o = experiment(&spec, &d.join("out"), &[&format!("--run-timeout={v}")]);
        assert_eq!(o.status.code(), Some(1), "{v}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("--run-timeout") && stderr(&o).contains("positive, finite"),
            "{v}: {}",
            stderr(&o)
        );
    }
    let o = experiment(&spec, &d.join("out"), &["--run-timeout", "600"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Cuts results.csv's last line at `keep` bytes before its end (dropping its line end).
fn cut_last_line(path: &Path, keep_from_end: usize) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'));
    let cut = &text[..text.len() - 1 - keep_from_end];
    std::fs::write(path, cut).unwrap();
}

#[test]
fn a_row_cut_inside_its_last_column_is_run_again_on_resume() {
    let d = temp_dir("cut-row");
    let spec = d.join("s.toml");
    std::fs::write(&spec, "scenes = [\"cornell\"]\nresolutions = [\"8x8\"]\nphotons = [100, 200, 300]\niterations = [1]\n").unwrap();
    let out = d.join("out");
    assert!(experiment(&spec, &out, &[]).status.success());
    let rp = out.join("results.csv");
    let whole = ppmlab::experiment::results::read_csv::<ppmlab::experiment::results::Row>(&rp)
        .unwrap()
        .0;
    let last_version = whole.last().unwrap().version.clone();
    assert!(last_version.len() > 4);
    // Cuts: inside the last column (the version), just before the line end, inside the first
    // (the key). The last line is measured before each cut: rows run again differ in length (their
    // times), and a cut past the line's start would cut the row before it too.
    let last_len = || {
        std::fs::read_to_string(&rp)
            .unwrap()
            .lines()
            .last()
            .unwrap()
            .len()
    };
    for (what, drop) in [
        (
            "inside the version",
            &(|_| 3usize) as &dyn Fn(usize) -> usize,
        ),
        ("before the line end", &|_| 0),
        ("inside the key", &|len| len - 5),
    ] {
        let drop = drop(last_len());
        cut_last_line(&rp, drop);
        let o = experiment(&spec, &out, &["--resume"]);
        assert!(o.status.success(), "{what}: {}", stderr(&o));
        assert!(
            stdout(&o).contains("3 runs planned: 2 skipped (already in results.csv), 1 ok"),
            "{what}: {}",
            stdout(&o)
        );
        let rows =
            ppmlab::experiment::results::read_csv::<ppmlab::experiment::results::Row>(&rp).unwrap();
        assert_eq!(rows.1, 0, "{what}: the file is clean again");
        assert_eq!(rows.0.len(), 3, "{what}");
        assert!(
            rows.0.iter().all(|r| r.version == last_version),
            "{what}: whole versions"
        );
    }
    // An intact file: nothing runs again.
    let o = experiment(&spec, &out, &["--resume"]);
    assert!(stdout(&o).contains("3 skipped"), "{}", stdout(&o));
}

#[test]
fn partition_accepts_only_the_flags_it_uses() {
    let d = temp_dir("partition-flags");
    let out = d.join("out");
    let base = [
        "partition",
        "--scene",
        "cornell",
        "--width",
        "16",
        "--height",
        "14",
        "--out",
        out.to_str().unwrap(),
    ];
    for (flag, value) in [
        ("--backend", Some("cpu")),
        ("--gather", Some("naive")),
        ("--iterations", Some("3")),
        ("--snapshots", Some("1")),
        ("--checkpoint-every", Some("2")),
        ("--alpha", Some("0.5")),
        ("--distance", Some("builtin")),
        ("--device", Some("0")),
        ("--count-tests", None),
    ] {
        let mut a = base.to_vec();
        a.push(flag);
        a.extend(value);
        let o = run(&a);
        assert_eq!(o.status.code(), Some(2), "{flag}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("unexpected argument '{flag}'")),
            "{flag}: {}",
            stderr(&o)
        );
    }
    let mut a = base.to_vec();
    a.extend([
        "--photons",
        "1500",
        "--radius",
        "0.05",
        "--seed",
        "4",
        "--workgroup",
        "32",
        "--grid-divisions",
        "20",
        "--partitioner",
        "morton",
    ]);
    let o = run(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("layout.json")).unwrap()).unwrap();
    assert_eq!(v["photons"], 1500);
    assert_eq!(v["width"], 16);
    assert!((v["initial_radius"].as_f64().unwrap() - 0.05).abs() < 1e-7);
    assert_eq!(v["stats"]["workgroup"], 32);
}

#[test]
fn render_quiet_prints_only_warnings_and_errors() {
    let d = temp_dir("quiet");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "render",
            "--backend",
            "cpu",
            "--width",
            "8",
            "--height",
            "8",
            "--photons",
            "200",
            "--iterations",
            "2",
            "--quiet",
            "--out",
        ];
        a.push(d.to_str().unwrap());
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let call = |extra: &[&str]| {
        let a = args(extra);
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        run(&refs)
    };
    let o = call(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o), "", "no summary, no 'wrote' lines");
    assert_eq!(stderr(&o), "", "no progress bar");
    assert!(d.join("render.exr").is_file() && d.join("checkpoint.bin").is_file());
    // A warning still prints.
    let o = call(&["--gather", "naive"]);
    assert!(o.status.success());
    assert_eq!(stdout(&o), "");
    assert!(
        stderr(&o).contains("warning:") && stderr(&o).contains("--gather naive"),
        "{}",
        stderr(&o)
    );
    // An error still prints.
    let o = call(&["--alpha", "2"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("error:") && stderr(&o).contains("--alpha"),
        "{}",
        stderr(&o)
    );
    // Interrupted, quiet: the warning that names --resume still prints, exit 130.
    let o = call(&["--stop-after", "1"]);
    assert_eq!(o.status.code(), Some(130));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
}

#[test]
fn devices_json_is_one_object_with_the_facts_of_the_table() {
    for backend in ["auto", "cpu"] {
        let o = run(&["devices", "--json", "--backend", backend]);
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert_eq!(v["opencl_built"], ppmlab::opencl::BUILT);
        assert!(v["cpu"]["rayon_threads"].as_u64().unwrap() >= 1);
        let devices = v["opencl_devices"].as_array().unwrap();
        let present = ppmlab::opencl::device_available();
        assert_eq!(v["auto_backend"], if present { "opencl" } else { "cpu" });
        if backend == "cpu" || !present {
            assert!(devices.is_empty(), "{backend}: {v}");
        } else {
            assert!(!devices.is_empty());
            for d in devices {
                for k in [
                    "index",
                    "platform",
                    "name",
                    "type",
                    "compute_units",
                    "max_workgroup",
                    "local_memory_bytes",
                    "max_allocation_bytes",
                ] {
                    assert!(d.get(k).is_some(), "{k} missing: {d}");
                }
            }
        }
    }
    if !ppmlab::opencl::device_available() {
        let o = run(&["devices", "--json", "--backend", "opencl"]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    } else {
        let o = run(&["devices", "--json", "--device", "999"]);
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains("--device 999"), "{}", stderr(&o));
    }
}

/// A spec may name any partitioner as NAME+packets; an unknown NAME is refused, naming the spec
/// and the suffix form, before any run.
#[test]
fn specs_take_partitioners_plus_packets() {
    let d = temp_dir("spec-packets");
    let spec = d.join("s.toml");
    let body = "scenes = [\"cornell\"]\nresolutions = [\"16x16\"]\nphotons = [500]\n\
                iterations = [1]\nbackends = [\"cpu\"]\n";
    std::fs::write(&spec, format!("{body}partitioners = [\"kmean+packets\"]\n")).unwrap();
    let o = experiment(&spec, &d.join("bad"), &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("s.toml") && e.contains("kmean+packets") && e.contains("NAME+packets"),
        "{e}"
    );
    assert!(!d.join("bad").join("results.csv").exists());
    std::fs::write(
        &spec,
        format!("{body}partitioners = [\"kmeans+packets\"]\n"),
    )
    .unwrap();
    let o = experiment(&spec, &d.join("ok"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(d.join("ok").join("results.csv")).unwrap();
    assert!(csv.contains("kmeans+packets"), "{csv}");
    let _ = std::fs::remove_dir_all(&d);
}

/// A spec's `packet_box = true` sets the packet box on its grid-packet runs only, and marks their
/// keys, so that the keys of runs without it stay as they were.
#[test]
fn specs_take_the_packet_box_for_grid_packet_runs() {
    let d = temp_dir("spec-packet-box");
    let spec = d.join("s.toml");
    std::fs::write(
        &spec,
        "scenes = [\"cornell\"]\nresolutions = [\"16x16\"]\nphotons = [500]\niterations = [1]\n\
         backends = [\"cpu\"]\ngathers = [\"grid-thread\", \"grid-packet\"]\npacket_box = true\n",
    )
    .unwrap();
    let o = experiment(&spec, &d.join("out"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(d.join("out").join("results.csv")).unwrap();
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|x| x == name).unwrap();
    let (key, gather, packet_box) = (col("key"), col("gather"), col("packet_box"));
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    for row in rows {
        let packets = &row[gather] == "grid-packet";
        assert_eq!(
            &row[packet_box],
            if packets { "true" } else { "false" },
            "{csv}"
        );
        assert_eq!(row[key].ends_with("|box"), packets, "{csv}");
    }
    let _ = std::fs::remove_dir_all(&d);
}
