//! `ppmlab gpu-model --evolution-check`: one row per layout and search, and each search's
//! layout predicted no slower, on the photons it was optimised for and the profile it was
//! optimised for, than the bisection and Hilbert layouts it could start from; bad sizes are
//! refused naming the flag.

mod common;

/// The table's rows as cells.
fn rows(out: &str) -> Vec<Vec<String>> {
    out.lines()
        .filter(|l| l.starts_with("| 64x56 |"))
        .map(|l| l.split('|').map(|c| c.trim().to_string()).collect())
        .collect()
}

#[test]
fn the_searches_are_never_slower_than_their_seed_layouts() {
    let o = common::run(&[
        "gpu-model",
        "--scene",
        "cornell",
        "--evolution-check",
        "--sizes",
        "64x56",
        "--photons",
        "5000",
        "--generations",
        "2",
        "--profile",
        "gt750m-ddr3,h100",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let r = rows(&out);
    // bisection, hilbert, then (1+1) and (4+8) for each of the two profiles
    assert_eq!(r.len(), 6, "{out}");
    // cells: "", size, layout, optimised for, fillers, search s, then per profile: ms, held out
    let col = |p: &str| if p == "gt750m-ddr3" { 6 } else { 8 };
    let ms = |row: &Vec<String>, p: &str| row[col(p)].parse::<f64>().unwrap();
    let seed_best = |p: &str| ms(&r[0], p).min(ms(&r[1], p));
    for row in &r[2..] {
        let p = row[3].as_str();
        assert!(row[2].starts_with("evolutionary"), "{row:?}");
        assert!(
            ms(row, p) <= seed_best(p),
            "{row:?} vs seeds {}",
            seed_best(p)
        );
    }
}

#[test]
fn bad_sizes_are_refused_naming_the_flag() {
    let o = common::run(&[
        "gpu-model",
        "--scene",
        "cornell",
        "--evolution-check",
        "--sizes",
        "64by56",
    ]);
    assert!(!o.status.success());
    assert!(
        common::stderr(&o).contains("--sizes: `64by56`"),
        "{}",
        common::stderr(&o)
    );
}
