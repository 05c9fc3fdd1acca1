//! The shared structs have the same size and field offsets on the device as in Rust; the kernel
//! RNG reproduces src/rng.rs bit for bit; the kernel grid agrees with ObjectGrid.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::cl::grid::GridHeader;
use ppmlab::cl::probe::Probe;
use ppmlab::types::*;
use ppmlab_clustering::ObjectGrid;
use rand::{Rng, SeedableRng};
use std::mem::{offset_of, size_of};

/// The probes run one at a time (concurrent buffer creation on PoCL was seen to fail).
static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn probe() -> Option<Probe> {
    if !common::opencl() {
        return None;
    }
    Some(Probe::new(0).expect("OpenCL probe"))
}

#[test]
fn struct_sizes_and_offsets_match() {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let Some(p) = probe() else { return };
    let dev = p.layout().unwrap();
    let rust: Vec<u32> = vec![
        size_of::<Material>(),
        offset_of!(Material, albedo),
        offset_of!(Material, emission),
        offset_of!(Material, kind),
        offset_of!(Material, ior),
        offset_of!(Material, _pad),
        size_of::<Triangle>(),
        offset_of!(Triangle, v0),
        offset_of!(Triangle, v1),
        offset_of!(Triangle, v2),
        offset_of!(Triangle, normal),
        offset_of!(Triangle, material),
        offset_of!(Triangle, object),
        offset_of!(Triangle, spawn_delta),
        offset_of!(Triangle, normal_codes),
        size_of::<Bvh4Node>(),
        offset_of!(Bvh4Node, min_x),
        offset_of!(Bvh4Node, min_y),
        offset_of!(Bvh4Node, min_z),
        offset_of!(Bvh4Node, max_x),
        offset_of!(Bvh4Node, max_y),
        offset_of!(Bvh4Node, max_z),
        offset_of!(Bvh4Node, child),
        size_of::<Hitpoint>(),
        offset_of!(Hitpoint, pos_r2),
        offset_of!(Hitpoint, normal_n),
        offset_of!(Hitpoint, weight),
        offset_of!(Hitpoint, tau),
        // the w words of weight and tau (kernels/types.h HP_OBJECT, HP_PIXEL, HP_VALID)
        offset_of!(Hitpoint, object_code),
        offset_of!(Hitpoint, pixel_code),
        size_of::<Photon>(),
        offset_of!(Photon, position),
        offset_of!(Photon, power),
        offset_of!(Photon, object),
        offset_of!(Photon, path),
        offset_of!(Photon, bounce),
        offset_of!(Photon, side),
        size_of::<PointLight>(),
        offset_of!(PointLight, position),
        offset_of!(PointLight, power),
        size_of::<Emitter>(),
        offset_of!(Emitter, power_pdf),
        offset_of!(Emitter, cdf),
        offset_of!(Emitter, triangle),
        offset_of!(Emitter, light),
        offset_of!(Emitter, _pad),
        size_of::<CameraData>(),
        offset_of!(CameraData, eye),
        offset_of!(CameraData, forward),
        offset_of!(CameraData, right),
        offset_of!(CameraData, up),
        size_of::<GridHeader>(),
        offset_of!(GridHeader, min_w),
        offset_of!(GridHeader, dims),
        offset_of!(GridHeader, base),
        offset_of!(GridHeader, row_axis),
        offset_of!(GridHeader, row_width),
        offset_of!(GridHeader, _pad),
    ]
    .into_iter()
    .map(|v| v as u32)
    .collect();
    assert_eq!(
        dev.len(),
        rust.len(),
        "probe returned {} values, expected {}",
        dev.len(),
        rust.len()
    );
    for (i, (d, r)) in dev.iter().zip(&rust).enumerate() {
        assert_eq!(d, r, "entry {i}: device {d}, Rust {r}");
    }
    println!("{} sizes/offsets agree", rust.len());
}

#[test]
fn kernel_rng_reproduces_rust_bit_for_bit() {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let Some(p) = probe() else { return };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut input: Vec<[u32; 4]> = (0..100_000)
        .map(|_| [rng.gen(), rng.gen(), rng.gen(), rng.gen_range(0..64)])
        .collect();
    input.extend((0..1000u32).map(|i| [1, i % 7, i, i % 40]));
    input.push([0, 0, 0, 0]);
    input.push([u32::MAX; 4]);
    let out = p.rng(&input).unwrap();
    for (c, o) in input.iter().zip(&out) {
        let u = ppmlab::rng::random_u32(c[0], c[1], c[2], c[3]);
        let f = ppmlab::rng::random_f32(c[0], c[1], c[2], c[3]);
        assert_eq!(o[0], u, "random_u32{c:?}");
        assert_eq!(o[1], f.to_bits(), "random_f32{c:?}");
    }
    println!("{} counters agree", input.len());
}

/// Random grids, each with one point: half anywhere in or around the box, half on a cell
/// boundary `min + k·w` (f32) moved by −2..=2 ulps on every axis, where a division computed
/// differently (by a reciprocal, approximately) would pick the neighbouring cell.
fn grid_cases() -> (Vec<ObjectGrid>, Vec<[f32; 3]>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut grids = Vec::new();
    let mut pts = Vec::new();
    for i in 0..100_000 {
        let min: [f32; 3] = [
            rng.gen_range(-100.0..100.0),
            rng.gen_range(-100.0..100.0),
            rng.gen_range(-100.0..100.0),
        ];
        let ext: [f32; 3] = [
            rng.gen_range(0.0..300.0),
            if rng.gen_bool(0.2) {
                0.0
            } else {
                rng.gen_range(0.0..300.0)
            },
            rng.gen_range(0.0..300.0),
        ];
        let max = [min[0] + ext[0], min[1] + ext[1], min[2] + ext[2]];
        let mut g = ObjectGrid::new(min, max, rng.gen_range(1..200));
        if i % 4 >= 2 {
            // Rows along any axis, cut finer along it (grid-packet's grids).
            g = g.with_rows(rng.gen_range(0..3), rng.gen_range(1..=8));
        }
        let q: [f32; 3] = if i % 2 == 0 {
            std::array::from_fn(|a| rng.gen_range(min[a] - 20.0..max[a] + 20.0))
        } else {
            std::array::from_fn(|a| {
                let mut b = g.min[a] + rng.gen_range(0..=g.dims[a]) as f32 * g.width_along(a);
                let steps: i32 = rng.gen_range(-2..=2);
                for _ in 0..steps.abs() {
                    b = if steps > 0 {
                        b.next_up()
                    } else {
                        b.next_down()
                    };
                }
                b
            })
        };
        grids.push(g);
        pts.push(q);
    }
    (grids, pts)
}

/// Every case's device cell and linear index equal ObjectGrid's; a failure lists how many
/// differ and, per differing axis, how far `(p − min) / w` lies from a whole number (in ulps
/// of the quotient).
fn check_grid(p: &Probe, build: &str) {
    let (grids, pts) = grid_cases();
    let out = p.grid(&grids, &pts).unwrap();
    let mut bad = Vec::new();
    for ((g, q), o) in grids.iter().zip(&pts).zip(&out) {
        let c = g.cell_of(*q);
        if [o[0], o[1], o[2]] == c && o[3] == g.linear_index(c) {
            continue;
        }
        let axes: Vec<String> = (0..3)
            .filter(|&a| o[a] != c[a])
            .map(|a| {
                let d = q[a] - g.min[a];
                let t = d as f64 / g.width_along(a) as f64;
                let quot = (d / g.width_along(a)).abs();
                let ulp = (quot.next_up() - quot) as f64;
                format!(
                    "axis {a}: device {} ObjectGrid {}, (p − min) / w {:.3} ulps from {}",
                    o[a],
                    c[a],
                    (t - t.round()).abs() / ulp,
                    t.round()
                )
            })
            .collect();
        bad.push(format!(
            "{q:?} in {g:?}: {axes:?} (linear {} vs {})",
            o[3],
            g.linear_index(c)
        ));
    }
    assert!(
        bad.is_empty(),
        "{build} build: {} of {} points land in another cell than ObjectGrid::cell_of; first:\n{}",
        bad.len(),
        pts.len(),
        bad[..bad.len().min(10)].join("\n")
    );
    println!(
        "{build} build: all {} points agree (half within 2 ulps of a cell boundary)",
        pts.len()
    );
}

/// The strict build (sort.cl bins photons under it) agrees with ObjectGrid bit for bit.
#[test]
fn kernel_grid_matches_object_grid() {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let Some(p) = probe() else { return };
    check_grid(&p, "strict");
}

/// The gather build (-cl-unsafe-math-optimizations: the gathers' cell ranges) agrees with
/// ObjectGrid too, so a gather visits the cells sort.cl binned its photons in. Measured on
/// PoCL 3.1 (CPU, LLVM 15): 0 of 100 000 points differ, none of the 50 000 within 2 ulps of a
/// boundary; dividing by a reciprocal (`d * (1 / w)`) instead would move 4.5 % of those
/// boundary coordinates to the neighbouring cell, so the cases do tell the two apart.
#[test]
fn kernel_grid_under_the_gather_build_matches_object_grid() {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !common::opencl() {
        return;
    }
    let p = Probe::new_with(0, true).expect("OpenCL probe, gather build");
    check_grid(&p, "gather (unsafe-math)");
}
