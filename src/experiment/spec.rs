//! Experiment specs (TOML): axes, groups of axes, a `[quick]` override, reference and
//! convergence settings. Unknown keys are refused with the list of valid ones.

use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Values of every sweep axis; `None` means "not set here" (a lower layer or the default
/// applies).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
pub struct Axes {
    /// Scenes: built-in names or paths (relative paths resolve against the spec's folder).
    pub scenes: Option<Vec<String>>,
    /// Resolutions as "WIDTHxHEIGHT".
    pub resolutions: Option<Vec<String>>,
    /// Photon paths per iteration.
    pub photons: Option<Vec<u32>>,
    /// Iterations.
    pub iterations: Option<Vec<u32>>,
    /// Backends: cpu, opencl, auto.
    pub backends: Option<Vec<String>>,
    /// Gather variants (see `GatherMethod`).
    pub gathers: Option<Vec<String>>,
    /// Distance modes: manual, builtin.
    pub distances: Option<Vec<String>>,
    /// Partitioner names (see the registry).
    pub partitioners: Option<Vec<String>>,
    /// Workgroup sizes W.
    pub workgroups: Option<Vec<usize>>,
    /// Grid division factors n.
    pub grid_divisions: Option<Vec<u32>>,
    /// PPM's α values.
    pub alphas: Option<Vec<f32>>,
    /// Seeds.
    pub seeds: Option<Vec<u32>>,
    /// Repetitions of every point.
    pub repetitions: Option<u32>,
    /// Initial radius R0 (absent = automatic).
    pub radius: Option<f32>,
    /// Count distance tests on the device (OpenCL).
    pub count_tests: Option<bool>,
    /// grid-packet's packet box (`--packet-box`) for every run (grid-packet runs only).
    pub packet_box: Option<bool>,
    /// Path-traced reference samples per pixel; 0 or absent = no error metrics.
    pub reference_spp: Option<u32>,
    /// Iteration counts at which error is measured (snapshot EXRs); needs a reference.
    pub snapshots: Option<Vec<u32>>,
}

pub(super) const AXIS_KEYS: &[&str] = &[
    "scenes",
    "resolutions",
    "photons",
    "iterations",
    "backends",
    "gathers",
    "distances",
    "partitioners",
    "workgroups",
    "grid_divisions",
    "alphas",
    "seeds",
    "repetitions",
    "radius",
    "count_tests",
    "packet_box",
    "reference_spp",
    "snapshots",
];

impl Axes {
    /// `self` with every field that `over` sets replaced by `over`'s value.
    pub fn overlay(&self, over: &Axes) -> Axes {
        macro_rules! pick {
            ($($f:ident),*) => { Axes { $($f: over.$f.clone().or_else(|| self.$f.clone())),* } };
        }
        pick!(
            scenes,
            resolutions,
            photons,
            iterations,
            backends,
            gathers,
            distances,
            partitioners,
            workgroups,
            grid_divisions,
            alphas,
            seeds,
            repetitions,
            radius,
            count_tests,
            packet_box,
            reference_spp,
            snapshots
        )
    }
}

/// A named sub-sweep: its axes overlay the spec's top-level axes.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
pub struct Group {
    /// Label used in reports (e.g. "table1", "baseline", "huge-beside-tiny").
    pub label: String,
    /// What the group measures (shown in the report).
    #[serde(default)]
    pub description: String,
    /// Label of the group this one is compared against (stability reports).
    pub baseline: Option<String>,
    /// Axis overrides.
    #[serde(flatten)]
    pub axes: Axes,
}

/// The `[quick]` table: axis overrides applied over everything, and optionally a subset of
/// groups.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
pub struct Quick {
    /// Only these groups run in the quick form (absent = all).
    pub groups: Option<Vec<String>>,
    /// Fixed RMSE for "time to reach" in the quick form.
    pub target_rmse: Option<f64>,
    /// Axis overrides.
    #[serde(flatten)]
    pub axes: Axes,
}

/// A whole spec.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
pub struct Spec {
    /// Name (defaults to the file stem).
    pub name: Option<String>,
    /// Free text shown at the top of the report.
    #[serde(default)]
    pub description: String,
    /// Report kind: generic, paper-tables, partitioners, convergence, stability.
    #[serde(default = "generic")]
    pub report: String,
    /// RMSE the convergence report measures "time to reach" for.
    pub target_rmse: Option<f64>,
    /// Wall-clock limit of one run in seconds: past it the render stops after its current
    /// iteration and the run is recorded as failed ("timed out").
    pub run_timeout_s: Option<f64>,
    /// Top-level axes.
    #[serde(flatten)]
    pub axes: Axes,
    /// Sub-sweeps; none = one sweep over the top-level axes.
    #[serde(default)]
    pub group: Vec<Group>,
    /// Overrides for `--quick`.
    pub quick: Option<Quick>,
    /// Folder of the spec file (scene paths resolve against it); not part of the TOML.
    #[serde(skip)]
    pub dir: PathBuf,
}

fn generic() -> String {
    "generic".into()
}

/// Report kinds a spec may ask for.
pub const REPORT_KINDS: &[&str] = &[
    "generic",
    "paper-tables",
    "partitioners",
    "convergence",
    "stability",
];

const SPEC_KEYS: &[&str] = &[
    "name",
    "description",
    "report",
    "target_rmse",
    "run_timeout_s",
    "group",
    "quick",
];
const GROUP_KEYS: &[&str] = &["label", "description", "baseline"];
const QUICK_KEYS: &[&str] = &["groups", "target_rmse"];

/// Checks the keys of a table against the valid ones, naming the table and listing them.
fn check_keys(
    table: &toml::Table,
    valid: &[&[&str]],
    origin: &str,
    what: &str,
) -> anyhow::Result<()> {
    let all: Vec<&str> = valid.iter().flat_map(|v| v.iter().copied()).collect();
    for k in table.keys() {
        if !all.contains(&k.as_str()) {
            anyhow::bail!(
                "{origin}: unknown key '{k}' in {what}; valid keys: {}",
                all.join(", ")
            );
        }
    }
    Ok(())
}

impl Spec {
    /// Parses spec text; `origin` names the source in errors, `dir` is where relative scene
    /// paths resolve.
    pub fn parse(text: &str, origin: &str, dir: &Path) -> anyhow::Result<Spec> {
        let table: toml::Table =
            toml::from_str(text).map_err(|e| anyhow::anyhow!("{origin}: invalid TOML: {e}"))?;
        check_keys(&table, &[SPEC_KEYS, AXIS_KEYS], origin, "the spec")?;
        if table
            .get("group")
            .and_then(|g| g.as_array())
            .is_some_and(|g| g.is_empty())
        {
            anyhow::bail!(
                "{origin}: 'group' is an empty list; expected [[group]] tables (or no 'group' \
                 key for one sweep over the top-level axes)"
            );
        }
        if let Some(groups) = table.get("group").and_then(|g| g.as_array()) {
            for (i, g) in groups.iter().enumerate() {
                if let Some(t) = g.as_table() {
                    check_keys(
                        t,
                        &[GROUP_KEYS, AXIS_KEYS],
                        origin,
                        &format!("[[group]] #{}", i + 1),
                    )?;
                }
            }
        }
        if let Some(t) = table.get("quick").and_then(|q| q.as_table()) {
            check_keys(t, &[QUICK_KEYS, AXIS_KEYS], origin, "[quick]")?;
        }
        let mut spec: Spec =
            toml::from_str(text).map_err(|e| anyhow::anyhow!("{origin}: invalid spec: {e}"))?;
        spec.check_not_empty(origin)?;
        if !REPORT_KINDS.contains(&spec.report.as_str()) {
            anyhow::bail!(
                "{origin}: unknown report '{}'; expected one of: {}",
                spec.report,
                REPORT_KINDS.join(", ")
            );
        }
        let mut seen = std::collections::HashSet::new();
        for g in &spec.group {
            if !seen.insert(g.label.clone()) {
                anyhow::bail!(
                    "{origin}: two groups are labelled '{}'; expected unique labels",
                    g.label
                );
            }
        }
        if let Some(q) = &spec.quick {
            for l in q.groups.iter().flatten() {
                if !spec.group.iter().any(|g| &g.label == l) {
                    anyhow::bail!(
                        "{origin}: [quick] groups names '{l}', which is not a group label"
                    );
                }
            }
        }
        spec.dir = dir.to_path_buf();
        Ok(spec)
    }

    /// Loads a spec file.
    pub fn load(path: &Path) -> anyhow::Result<Spec> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read the experiment spec", path.display()))?;
        let mut spec = Spec::parse(
            &text,
            &path.display().to_string(),
            path.parent().unwrap_or(Path::new(".")),
        )?;
        if spec.name.is_none() {
            spec.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        }
        Ok(spec)
    }

    /// The spec's name.
    pub fn name(&self) -> String {
        self.name.clone().unwrap_or_else(|| "experiment".into())
    }

    /// The target RMSE for "time to reach" (quick override when `quick`).
    pub fn target_rmse(&self, quick: bool) -> Option<f64> {
        if quick {
            if let Some(t) = self.quick.as_ref().and_then(|q| q.target_rmse) {
                return Some(t);
            }
        }
        self.target_rmse
    }

    /// The effective groups: each group's axes over the top level, then `[quick]` over both
    /// when `quick`. A spec without groups has one group labelled "all".
    pub fn effective_groups(&self, quick: bool) -> Vec<Group> {
        let groups = if self.group.is_empty() {
            vec![Group {
                label: "all".into(),
                ..Default::default()
            }]
        } else {
            self.group.clone()
        };
        let q = if quick { self.quick.clone() } else { None };
        groups
            .into_iter()
            .filter(|g| {
                q.as_ref()
                    .and_then(|q| q.groups.as_ref())
                    .is_none_or(|only| only.contains(&g.label))
            })
            .map(|mut g| {
                let mut axes = self.axes.overlay(&g.axes);
                if let Some(q) = &q {
                    axes = axes.overlay(&q.axes);
                }
                g.axes = axes;
                g
            })
            .collect()
    }
}

/// Parses "WIDTHxHEIGHT".
pub fn parse_resolution(s: &str) -> anyhow::Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', '×'])
        .ok_or_else(|| anyhow::anyhow!("resolution '{s}': expected WIDTHxHEIGHT, e.g. 320x280"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("resolution '{s}': width is not a number"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("resolution '{s}': height is not a number"))?;
    if w == 0 || h == 0 {
        anyhow::bail!("resolution '{s}': width and height must be at least 1");
    }
    Ok((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_list_valid_ones() {
        let e = Spec::parse("scenez = [\"cornell\"]", "t", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown key 'scenez'") && e.contains("scenes") && e.contains("workgroups"),
            "{e}"
        );
        let e = Spec::parse("[[group]]\nlabel = \"a\"\nfoo = 1", "t", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains("'foo'") && e.contains("label"), "{e}");
        let e = Spec::parse("[quick]\nbar = 1", "t", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains("'bar'") && e.contains("[quick]"), "{e}");
    }

    #[test]
    fn quick_overrides_groups() {
        let s = Spec::parse(
            "photons = [100000]\n[[group]]\nlabel = \"a\"\nresolutions = [\"1920x1080\"]\n[[group]]\nlabel = \"b\"\n[quick]\ngroups = [\"a\"]\nresolutions = [\"32x28\"]\n",
            "t",
            Path::new("."),
        )
        .unwrap();
        let g = s.effective_groups(true);
        assert_eq!(g.len(), 1);
        assert_eq!(
            g[0].axes.resolutions.as_deref(),
            Some(&["32x28".to_string()][..])
        );
        assert_eq!(g[0].axes.photons.as_deref(), Some(&[100000][..]));
        assert_eq!(
            s.effective_groups(false)[0].axes.resolutions.as_deref(),
            Some(&["1920x1080".to_string()][..])
        );
        assert_eq!(parse_resolution("320x280").unwrap(), (320, 280));
    }
}
