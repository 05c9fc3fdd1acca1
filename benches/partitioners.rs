//! Build time of every partitioner on the real `cornell` hitpoints at 320×280 and 1920×1080
//! (W = 64). `PPMLAB_BENCH_SIZES=320x280` restricts the sizes.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use ppmlab::clustering::{PartitionerConfig, Registry};
use ppmlab::pipeline::{initial_radius, sites};
use ppmlab::scene::file::load_scene;
use ppmlab::settings::RenderSettings;
use std::time::Duration;

fn sizes() -> Vec<(u32, u32)> {
    let spec = std::env::var("PPMLAB_BENCH_SIZES").unwrap_or_else(|_| "320x280,1920x1080".into());
    spec.split(',')
        .filter_map(|s| s.split_once('x'))
        .filter_map(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
        .collect()
}

fn bench(c: &mut Criterion) {
    let scene = load_scene("cornell").expect("cornell loads");
    let registry = Registry::with_builtins();
    for (w, h) in sizes() {
        let s = RenderSettings {
            width: w,
            height: h,
            ..Default::default()
        };
        let samples = ppmlab::cpu::eye::eye_pass(&scene, w, h, 1);
        let r0 = initial_radius(&scene, &s, &samples);
        let mut hp = samples.hitpoints;
        hp.iter_mut().for_each(|p| p.pos_r2[3] = r0 * r0);
        let site_list = sites(&hp);
        let mut group = c.benchmark_group(format!("partition_cornell_{w}x{h}"));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(100))
            .measurement_time(Duration::from_secs(if w * h > 1_000_000 { 60 } else { 10 }));
        for name in registry.names() {
            let cfg = PartitionerConfig {
                workgroup: 64,
                seed: 1,
                grid_divisions: 64,
                ..Default::default()
            };
            let p = registry.build(&name, &cfg).expect("builtin builds");
            group.bench_function(BenchmarkId::from_parameter(&name), |b| {
                b.iter(|| p.partition(&site_list).expect("partition succeeds"))
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
