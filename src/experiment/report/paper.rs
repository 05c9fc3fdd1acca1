//! The paper's published figures (T. Lysek, "Progressive photon mapping na GPU"; GT 750M GPU, i7-4702MQ CPU; docs/paper.md). Data from the paper, used only as a comparison column.

/// Table 1 (320×280, 100k photons): block, GPU ms, CPU ms.
pub const TABLE1: [(&str, f64, f64); 4] = [
    ("ray tracing", 0.706, 1172.0),
    ("photon tracing", 7.897, 317.0),
    ("hitpoint illumination", 2041.0, 1593.0),
    ("synthesis", 0.247, 3.0),
];
/// Table 2 (1280×1080, 100k photons): block, GPU ms, CPU ms.
pub const TABLE2: [(&str, f64, f64); 4] = [
    ("ray tracing", 12.107, 6197.0),
    ("photon tracing", 7.897, 317.0),
    ("hitpoint illumination", 38603.0, 23957.0),
    ("synthesis", 4.924, 91.0),
];
/// Table 3 (gather ms at 320×280 and 1920×1080): rung, our gather, our distance, ms, ms.
pub const TABLE3: [(&str, &str, &str, f64, f64); 6] = [
    ("naive", "naive", "builtin", 2041.0, 38603.0),
    ("local memory", "local", "builtin", 1109.0, 17750.0),
    ("photon sorting", "photon-sorted", "builtin", 611.0, 10539.0),
    (
        "hitpoint sorting",
        "hitpoint-sorted",
        "builtin",
        484.0,
        8384.0,
    ),
    (
        "hitpoint sorting + local memory",
        "hitpoint-sorted-local",
        "builtin",
        327.0,
        5422.0,
    ),
    (
        "… + manual distance",
        "hitpoint-sorted-local",
        "manual",
        125.0,
        1941.0,
    ),
];
/// Table 4 (measured with the k-means layout's fillers): rung, our gather, ms, ms.
pub const TABLE4: [(&str, &str, f64, f64); 2] = [
    (
        "hitpoint sorting + local memory",
        "hitpoint-sorted-local",
        172.0,
        2852.0,
    ),
    ("uniform grid (+ k-means clusters)", "grid", 87.0, 730.0),
];
/// The paper's filler share with k-means at 1920×1080.
pub const KMEANS_FILLER_1080P: f64 = 0.33;
