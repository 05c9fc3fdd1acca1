//! Specs that would run nothing, or the built-in default sweep by accident, are refused naming
//! the key: an empty axis, `repetitions = 0`, `group = []` (checked while parsing),
//! `[quick] groups = []`, a spec that sets no axis, a `run_timeout_s` that is not a positive
//! finite number.

use super::spec::{Axes, Spec, AXIS_KEYS};

impl Axes {
    /// Refuses an axis given as an empty list (it would plan no run) and `repetitions = 0`,
    /// naming the key and the table (`what`). `snapshots = []` is allowed: no snapshots.
    pub fn check_not_empty(&self, origin: &str, what: &str) -> anyhow::Result<()> {
        let v = serde_json::to_value(self)?;
        for key in AXIS_KEYS {
            if *key == "snapshots" {
                continue;
            }
            if v[key].as_array().is_some_and(|a| a.is_empty()) {
                anyhow::bail!(
                    "{origin}: '{key}' in {what} is empty, so the sweep would run nothing; \
                     expected at least one value (or leave '{key}' out for the default)"
                );
            }
        }
        if self.repetitions == Some(0) {
            anyhow::bail!(
                "{origin}: 'repetitions' in {what} is 0, so the sweep would run nothing; expected \
                 at least 1"
            );
        }
        Ok(())
    }

    /// True when no axis is set.
    pub fn is_unset(&self) -> bool {
        *self == Axes::default()
    }
}

impl Spec {
    /// Refuses a spec that plans nothing or only the built-in default sweep by accident: no
    /// axis set anywhere, an empty axis, `group = []`, `[quick] groups = []`, and a
    /// `run_timeout_s` that is no positive finite number.
    pub(super) fn check_not_empty(&self, origin: &str) -> anyhow::Result<()> {
        let quick_axes = self.quick.as_ref().map(|q| &q.axes);
        if self.axes.is_unset()
            && self.group.iter().all(|g| g.axes.is_unset())
            && quick_axes.is_none_or(Axes::is_unset)
        {
            anyhow::bail!(
                "{origin}: the spec sets no axis, so it would run the built-in default sweep; \
                 expected at least one of: {}",
                AXIS_KEYS.join(", ")
            );
        }
        self.axes.check_not_empty(origin, "the spec")?;
        for (i, g) in self.group.iter().enumerate() {
            g.axes
                .check_not_empty(origin, &format!("[[group]] #{} '{}'", i + 1, g.label))?;
        }
        if let Some(q) = &self.quick {
            q.axes.check_not_empty(origin, "[quick]")?;
            if q.groups.as_ref().is_some_and(|g| g.is_empty()) {
                anyhow::bail!(
                    "{origin}: 'groups' in [quick] is empty, so the quick form would run \
                     nothing; expected at least one group label (or leave it out for all)"
                );
            }
        }
        if let Some(t) = self.run_timeout_s {
            if !(t > 0.0 && t.is_finite()) {
                anyhow::bail!(
                    "{origin}: run_timeout_s = {t}: expected a positive, finite number of seconds"
                );
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn empty_axes_and_empty_specs_are_refused_naming_the_key() {
        let p = |t: &str| {
            Spec::parse(t, "t.toml", Path::new("."))
                .map(|_| ())
                .unwrap_err()
                .to_string()
        };
        for (text, needles) in [
            ("", &["t.toml", "sets no axis", "scenes"][..]),
            ("name = \"x\"\ndescription = \"d\"\n", &["sets no axis"][..]),
            ("scenes = []\n", &["'scenes' in the spec is empty"][..]),
            (
                "scenes = [\"cornell\"]\nworkgroups = []\n",
                &["'workgroups' in the spec is empty"][..],
            ),
            (
                "photons = [10]\n[[group]]\nlabel = \"a\"\nseeds = []\n",
                &["'seeds' in [[group]] #1 'a' is empty"][..],
            ),
            (
                "photons = [10]\n[quick]\nresolutions = []\n",
                &["'resolutions' in [quick] is empty"][..],
            ),
            (
                "photons = [10]\n[[group]]\nlabel = \"a\"\n[quick]\ngroups = []\n",
                &["'groups' in [quick] is empty"][..],
            ),
            (
                "photons = [10]\nrepetitions = 0\n",
                &["'repetitions'", "is 0"][..],
            ),
            (
                "photons = [10]\ngroup = []\n",
                &["'group' is an empty list"][..],
            ),
            (
                "photons = [10]\nrun_timeout_s = nan\n",
                &["run_timeout_s = NaN"][..],
            ),
            (
                "photons = [10]\nrun_timeout_s = -1.0\n",
                &["run_timeout_s = -1"][..],
            ),
            (
                "photons = [10]\nrun_timeout_s = inf\n",
                &["run_timeout_s = inf"][..],
            ),
        ] {
            let e = p(text);
            for n in needles {
                assert!(e.contains(n), "{text:?}: {e}");
            }
        }
        // Axes set only in a group or only in [quick] make a spec; `snapshots = []` is allowed.
        for ok in [
            "[[group]]\nlabel = \"a\"\nphotons = [10]\n",
            "[quick]\nphotons = [10]\n",
            "photons = [10]\nsnapshots = []\n",
        ] {
            Spec::parse(ok, "t.toml", Path::new(".")).unwrap();
        }
    }
}
