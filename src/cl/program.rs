//! Kernel sources (embedded with `include_str!`, headers prepended, so the binary needs no
//! files) and the program build with the distance mode and test counting as defines.

use crate::gather_method::DistanceMode;
use ocl::{Context, Device, Program};
use ppmlab_clustering::gather_method::PACKET_LANE_WIDTHS;

/// Headers in dependency order.
pub const HEADERS: &[(&str, &str)] = &[
    ("types.h", include_str!("../../kernels/types.h")),
    ("rng.h", include_str!("../../kernels/rng.h")),
    ("geometry.h", include_str!("../../kernels/geometry.h")),
    ("sampling.h", include_str!("../../kernels/sampling.h")),
    ("surface.h", include_str!("../../kernels/surface.h")),
    ("grid.h", include_str!("../../kernels/grid.h")),
    ("lit_side.h", include_str!("../../kernels/lit_side.h")),
    (
        "gather_common.h",
        include_str!("../../kernels/gather_common.h"),
    ),
];

/// One kernel file per stage and per gather rung.
pub const KERNELS: &[(&str, &str)] = &[
    ("eye.cl", include_str!("../../kernels/eye.cl")),
    ("photon.cl", include_str!("../../kernels/photon.cl")),
    ("sort.cl", include_str!("../../kernels/sort.cl")),
    ("grid_adapt.cl", include_str!("../../kernels/grid_adapt.cl")),
    ("scatter.cl", include_str!("../../kernels/scatter.cl")),
    (
        "gather_naive.cl",
        include_str!("../../kernels/gather_naive.cl"),
    ),
    (
        "gather_local.cl",
        include_str!("../../kernels/gather_local.cl"),
    ),
    (
        "gather_sorted.cl",
        include_str!("../../kernels/gather_sorted.cl"),
    ),
    (
        "gather_sorted_local.cl",
        include_str!("../../kernels/gather_sorted_local.cl"),
    ),
    (
        "gather_grid.cl",
        include_str!("../../kernels/gather_grid.cl"),
    ),
    (
        "gather_grid_thread.cl",
        include_str!("../../kernels/gather_grid_thread.cl"),
    ),
    (
        "gather_grid_packet.cl",
        include_str!("../../kernels/gather_grid_packet.cl"),
    ),
    (
        PACKET_TEMPLATE,
        include_str!("../../kernels/gather_grid_packet_lanes.cl"),
    ),
    (
        "gather_stochastic.cl",
        include_str!("../../kernels/gather_stochastic.cl"),
    ),
    (
        "gather_pairs.cl",
        include_str!("../../kernels/gather_pairs.cl"),
    ),
    ("synthesis.cl", include_str!("../../kernels/synthesis.cl")),
    ("probe.cl", include_str!("../../kernels/probe.cl")),
];

/// Kernel files of the gather program (built with relaxed floating point so that the gathers'
/// sums vectorise; the counting rule's band and the flux tolerance of the exactness tests
/// cover the difference).
pub const GATHER_FILES: &[&str] = &[
    "gather_naive.cl",
    "gather_local.cl",
    "gather_sorted.cl",
    "gather_sorted_local.cl",
    "gather_grid.cl",
    "gather_grid_thread.cl",
    "gather_grid_packet.cl",
    PACKET_TEMPLATE,
    "gather_stochastic.cl",
    "gather_pairs.cl",
];

/// Extra options of the gather program.
pub const GATHER_OPTIONS: &str = "-cl-unsafe-math-optimizations ";

/// The source of the strict program (eye, photon, sort, synthesis, probes: FP contraction off,
/// the kernels mirror the CPU's operation order) or of the gather program.
pub fn source_of(gather: bool) -> String {
    let strict = if gather { "" } else { STRICT };
    source_with(strict, |n| GATHER_FILES.contains(&n) == gather)
}

/// The strict build's first line: the kernels mirror the CPU's operation order.
const STRICT: &str = "#pragma OPENCL FP_CONTRACT OFF\n";

/// `prelude`, every header, then the kernel files `keep` names, each through [`push_file`].
pub fn source_with(prelude: &str, keep: impl Fn(&str) -> bool) -> String {
    let mut s = String::from(prelude);
    for (name, text) in HEADERS
        .iter()
        .chain(KERNELS.iter().filter(|(n, _)| keep(n)))
    {
        push_file(&mut s, name, text);
    }
    s
}

/// grid-packet's kernel template (kernels/gather_grid_packet_lanes.cl), instantiated twice per
/// width of [`PACKET_LANE_WIDTHS`]: as `gather_grid_packet{lanes}` and, with `PACKET_BOX`
/// defined (`--packet-box`), as `gather_grid_packet_box{lanes}`.
pub const PACKET_TEMPLATE: &str = "gather_grid_packet_lanes.cl";

/// The kernel-name suffix of a packet-box instantiation, before the width.
const PACKET_BOX_SUFFIX: &str = "_box";

/// The name of grid-packet's kernel for packets of `lanes` slots, with the packet box or not.
pub fn packet_kernel_name(lanes: usize, packet_box: bool) -> String {
    let suffix = if packet_box { PACKET_BOX_SUFFIX } else { "" };
    format!("gather_grid_packet{suffix}{lanes}")
}

/// Appends a source file: the packet template once per width, with the macros it is written
/// against defined around it, every other file as it is.
fn push_file(s: &mut String, name: &str, text: &str) {
    if name != PACKET_TEMPLATE {
        s.push_str(&format!("/* ---- {name} ---- */\n{text}\n"));
        return;
    }
    for w in PACKET_LANE_WIDTHS {
        for (suffix, define) in [("", ""), (PACKET_BOX_SUFFIX, "#define PACKET_BOX 1\n")] {
            s.push_str(&format!(
                "/* ---- {name}, {w} lanes{suffix} ---- */\n{define}#define LANES {w}u\n\
                 #define floatL float{w}\n#define intL int{w}\n#define vloadL vload{w}\n\
                 #define vstoreL vstore{w}\n#define PL(name) name##{suffix}{w}\n{text}\n\
                 #undef LANES\n#undef floatL\n#undef intL\n#undef vloadL\n#undef vstoreL\n\
                 #undef PL\n#undef PACKET_BOX\n"
            ));
        }
    }
}

/// Every header and kernel file, strict floating point.
pub fn source() -> String {
    source_with(STRICT, |_| true)
}

/// Compiler options for a distance mode and test counting.
pub fn options(distance: DistanceMode, count_tests: bool, correctly_rounded: bool) -> String {
    let mut o = String::new();
    if correctly_rounded {
        o.push_str("-cl-fp32-correctly-rounded-divide-sqrt ");
    }
    if distance == DistanceMode::Manual {
        o.push_str("-D DISTANCE_MANUAL=1 ");
    }
    if count_tests {
        o.push_str("-D COUNT_TESTS=1 ");
    }
    o
}

/// Builds the program; a failure carries the compiler log.
pub fn build(context: &Context, device: Device, opts: &str) -> anyhow::Result<Program> {
    build_src(context, device, opts, source())
}

/// Builds `src`; a failure carries the compiler log.
pub fn build_src(
    context: &Context,
    device: Device,
    opts: &str,
    src: String,
) -> anyhow::Result<Program> {
    Program::builder()
        .src(src)
        .devices(device)
        .cmplr_opt(opts)
        .build(context)
        .map_err(|e| anyhow::anyhow!("OpenCL kernel build failed (options: {opts}):\n{e}"))
}
