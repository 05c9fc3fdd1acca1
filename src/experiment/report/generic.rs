//! The generic report's chart: gather time per run.

use super::*;

/// Charts of the generic report: gather time per run.
pub fn generic_charts(a: &Analysis) -> Vec<Chart> {
    let mut c = Chart::new(
        "gather_per_run",
        "Median gather time per run",
        "run (row of results.csv)",
        "gather time (ms)",
    );
    c.log_y = true;
    let by_backend = distinct(
        a.rows
            .iter()
            .filter(|r| r.ok())
            .map(|r| r.backend_used.clone()),
    );
    for (i, b) in by_backend.iter().enumerate() {
        let pts = a
            .rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.ok() && &r.backend_used == b)
            .filter_map(|(k, r)| Some((k as f64, r.gather_ms?)))
            .collect();
        c.series.push(Series::points(
            b,
            COLOURS[i % COLOURS.len()],
            MARKERS[i % MARKERS.len()],
            pts,
        ));
    }
    vec![c]
}
