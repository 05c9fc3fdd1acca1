//! The checks a resumed render must pass: the same scene (fingerprint), the same settings where
//! they change the result, no fewer iterations, and hitpoints that match a fresh eye pass.

use super::Checkpoint;
use crate::fingerprint::SceneFingerprint;
use crate::settings::RenderSettings;
use crate::types::Hitpoint;
use anyhow::bail;

/// Settings a resumed render may change: they do not change the result up to the iterations
/// done (`iterations` only upward, checked by [`Checkpoint::check_extension`]).
const MAY_DIFFER: &[&str] = &[
    "device",
    "snapshots",
    "checkpoint_every",
    "count_tests",
    "iterations",
];
impl Checkpoint {
    /// Refuses a scene other than the checkpoint's, naming the parts that changed.
    pub fn check_scene(&self, now: &SceneFingerprint, origin: &str) -> anyhow::Result<()> {
        let d = self.fingerprint.differences(now);
        if !d.is_empty() {
            bail!(
                "{origin}: the scene '{}' changed since the checkpoint was written (changed: {}); \
                 resume with the scene as it was, or start a new render",
                self.settings.scene,
                d.join(", ")
            );
        }
        Ok(())
    }

    /// Refuses to continue to fewer iterations than are done (`iterations` of a resumed render
    /// may only grow: `--resume DIR --iterations N` extends a render to N).
    pub fn check_extension(&self, iterations: u32, origin: &str) -> anyhow::Result<()> {
        if iterations < self.iterations_done {
            bail!(
                "{origin}: the checkpoint holds {} iterations; --iterations {iterations} would \
                 go back; expected more than {}",
                self.iterations_done,
                self.iterations_done
            );
        }
        Ok(())
    }

    /// Refuses settings that would give a different result than continuing this checkpoint
    /// (everything but the device, snapshots, checkpoint interval, test counting and the
    /// iterations must match).
    pub fn check_settings(&self, s: &RenderSettings, origin: &str) -> anyhow::Result<()> {
        let (a, b) = (
            serde_json::to_value(&self.settings)?,
            serde_json::to_value(s)?,
        );
        let mut diffs = Vec::new();
        if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
            for (key, x) in a {
                if MAY_DIFFER.contains(&key.as_str()) {
                    continue;
                }
                let y = &b[key];
                if x != y {
                    let show = |v: &serde_json::Value| match v {
                        serde_json::Value::String(t) => t.clone(),
                        serde_json::Value::Null => "auto".into(),
                        other => other.to_string(),
                    };
                    diffs.push(format!(
                        "--{} {} (this run: {})",
                        key.replace('_', "-"),
                        show(x),
                        show(y)
                    ));
                }
            }
        }
        if !diffs.is_empty() {
            bail!("{origin}: the checkpoint was written with other settings: {}; resume with the checkpoint's settings", diffs.join(", "));
        }
        Ok(())
    }

    /// Checks the checkpoint's hitpoints against a fresh eye pass of the same scene and settings
    /// (`initial`: the real hitpoints with R0 set): same count, pixels, objects and positions.
    pub fn check_hitpoints(
        &self,
        initial: &[Hitpoint],
        initial_radius: f32,
        origin: &str,
    ) -> anyhow::Result<()> {
        if self.hitpoints.len() != initial.len() {
            bail!(
                "{origin}: the checkpoint holds {} hitpoints but the eye pass of scene '{}' at {}×{} gives {}; the scene or settings changed since it was written",
                self.hitpoints.len(),
                self.settings.scene,
                self.settings.width,
                self.settings.height,
                initial.len()
            );
        }
        if self.initial_radius.to_bits() != initial_radius.to_bits()
            && (self.initial_radius - initial_radius).abs() > 1e-5 * initial_radius.abs()
        {
            bail!("{origin}: the checkpoint's initial radius {} differs from this run's {}; the scene changed since it was written", self.initial_radius, initial_radius);
        }
        let pixels = self.settings.width as u64 * self.settings.height as u64;
        for (i, (c, h)) in self.hitpoints.iter().zip(initial).enumerate() {
            let moved = (0..3)
                .any(|k| (c.pos_r2[k] - h.pos_r2[k]).abs() > 1e-4 * (1.0 + h.pos_r2[k].abs()));
            if c.pixel_code != h.pixel_code
                || c.object_code != h.object_code
                || c.pixel() as u64 >= pixels
                || moved
            {
                bail!("{origin}: hitpoint {i} (pixel {}) does not match this run's eye pass; the scene changed since the checkpoint was written", c.pixel());
            }
            let state = [c.pos_r2[3], c.normal_n[3], c.tau[0], c.tau[1], c.tau[2]];
            if state.iter().any(|v| !v.is_finite()) || c.pos_r2[3] <= 0.0 || c.normal_n[3] < 0.0 {
                bail!("{origin}: hitpoint {i} has an invalid state (R² {}, N {}, τ {:?}); the checkpoint is corrupt", c.pos_r2[3], c.normal_n[3], &c.tau[..3]);
            }
        }
        Ok(())
    }
}
