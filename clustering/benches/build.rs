//! Build time of every partitioner on synthetic Cornell-box clouds: 320×280 always,
//! 1920×1080 when `PPMLAB_BENCH_FULL=1`. The evolutionary partitioner runs 5 generations.
use criterion::{criterion_group, criterion_main, Criterion};
use ppmlab_clustering::synthetic::cornell_hitpoints;
use ppmlab_clustering::{PartitionerConfig, Registry};
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut sizes = vec![(320usize, 280usize)];
    if std::env::var("PPMLAB_BENCH_FULL").is_ok_and(|v| v == "1") {
        sizes.push((1920, 1080));
    }
    let reg = Registry::with_builtins();
    let cfg = PartitionerConfig {
        generations: Some(5),
        ..Default::default()
    };
    for (w, h) in sizes {
        let sites = cornell_hitpoints(w, h, 4.0);
        let mut g = c.benchmark_group(format!("build_{w}x{h}"));
        g.sample_size(10)
            .measurement_time(Duration::from_secs(if w > 1000 { 60 } else { 5 }));
        for name in reg.names() {
            let p = reg.build(&name, &cfg).unwrap();
            g.bench_function(&name, |b| b.iter(|| p.partition(&sites).unwrap()));
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
