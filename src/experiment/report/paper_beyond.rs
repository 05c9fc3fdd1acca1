//! The paper-tables report's "beyond the paper" section: the rungs past the paper's ladder
//! (groups labelled `beyond…`), each beside `grid-thread` of the same group, size and layout.

use super::paper_tables::gather_of;
use super::*;

/// The section, empty when the experiment has no `beyond` group.
pub(super) fn beyond_the_paper(a: &Analysis) -> String {
    let mut s = String::new();
    if !a.has_group("beyond") {
        return s;
    }
    let rows = a.ok_in("beyond");
    let sizes = resolutions(&a.all_in("beyond"));
    let _ = writeln!(
        s,
        "### Beyond the paper — rungs past its ladder (median gather ms per iteration; ratio to \
         `grid-thread` of the same size and layout)\n"
    );
    for b in ladder_backends(&rows) {
        let mine: Vec<&Row> = rows
            .iter()
            .copied()
            .filter(|r| r.backend_used == b)
            .collect();
        let mut t = Vec::new();
        for (g, p) in distinct(
            mine.iter()
                .map(|r| (r.gather.clone(), r.partitioner.clone())),
        ) {
            let mut cells = vec![format!("`{g}`, {p}")];
            for &sz in &sizes {
                let ms = gather_of(&mine, &b, &g, None, Some(&p), Some(sz));
                let base = gather_of(&mine, &b, "grid-thread", None, Some(&p), Some(sz));
                cells.push(n(ms));
                cells.push(ratio(ms, base));
            }
            t.push(cells);
        }
        let mut headers = vec!["rung, layout".to_string()];
        for (w, h) in &sizes {
            headers.push(format!("{w}×{h} (ms)"));
            headers.push("÷ grid-thread".into());
        }
        let h: Vec<&str> = headers.iter().map(|x| x.as_str()).collect();
        let _ = writeln!(s, "**Backend `{b}`**\n");
        s.push_str(&table(&h, &t));
        s.push('\n');
    }
    s.push_str(
        "The whole iteration's gather, with its progressive update, on the run's own radii; the \
         frozen-state comparison of the rungs (same hitpoints, radii and photons), with tests \
         per hitpoint, is `ppmlab bench-gather`'s (README, gather ladder).\n\n",
    );
    s
}
