//! Adding a partitioner: implement one trait in one file, register it, and the CLI and the
//! experiment runner can use it by name.
//!
//! ```text
//! cargo run --release --example custom_partitioner -- partition --partitioner slab --out out/slab
//! cargo run --release --example custom_partitioner -- render --partitioner slab --gather grid
//! cargo run --release --example custom_partitioner -- experiment experiments/partitioners.toml --quick
//! ```
//! (an experiment spec names it like any built-in: `partitioners = ["hilbert", "slab"]`).

use ppmlab::clustering::{
    HitpointSite, PartitionError, Partitioner, PartitionerConfig, Registry, WorkgroupLayout,
};

/// Slab order: within each object, sort hitpoints along the axis of largest extent and cut the
/// sorted run into workgroups. A deliberately simple baseline.
struct Slab {
    workgroup: usize,
}

impl Partitioner for Slab {
    fn name(&self) -> &str {
        "slab"
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({ "workgroup": self.workgroup })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        let mut by_object: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
        for (i, s) in sites.iter().enumerate() {
            by_object.entry(s.object).or_default().push(i as u32);
        }
        let groups = by_object
            .into_iter()
            .map(|(object, mut members)| {
                let extent = |a: usize| {
                    let v = members.iter().map(|&i| sites[i as usize].position[a]);
                    v.clone().fold(f32::NEG_INFINITY, f32::max) - v.fold(f32::INFINITY, f32::min)
                };
                let axis = (0..3)
                    .max_by(|&a, &b| extent(a).total_cmp(&extent(b)))
                    .unwrap_or(0);
                members.sort_by(|&a, &b| {
                    sites[a as usize].position[axis].total_cmp(&sites[b as usize].position[axis])
                });
                (object, members)
            })
            .collect();
        // from_groups splits each object's run into workgroups of W and pads the last one.
        Ok(WorkgroupLayout::from_groups(self.workgroup, groups))
    }
}

fn slab(cfg: &PartitionerConfig) -> Result<Box<dyn Partitioner>, PartitionError> {
    if cfg.workgroup == 0 || !cfg.workgroup.is_power_of_two() {
        return Err(PartitionError::InvalidWorkgroup {
            value: cfg.workgroup,
        });
    }
    Ok(Box::new(Slab {
        workgroup: cfg.workgroup,
    }))
}

fn main() -> std::process::ExitCode {
    let mut registry = Registry::with_builtins();
    registry.register(
        "slab",
        "sort along the longest axis, cut into runs of W",
        slab,
    );
    ppmlab::cli::main_with(registry)
}
