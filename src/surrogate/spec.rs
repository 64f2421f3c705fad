//! The `[surrogate]` table of a campaign spec: what the campaign keeps for the surrogate (the
//! campaign's own key `pitch_history_points`, read here too) and how the networks are trained.
//! Every key has a default, so a campaign without the table (or a directory without a spec in
//! its metadata) still trains. See docs/surrogate.md.

use serde::{Deserialize, Serialize};

use crate::campaign::spec::{check_pitch_history_points, CampaignSpec};
use crate::error::{check, InputError};

/// The `[surrogate]` table.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SurrogateSpec {
    /// The campaign's option ([`CampaignSpec::pitch_history_points`]): each run's pitch history
    /// resampled onto this many points of normalised time tau = t / t_end in [0, 1] (column
    /// `pitch_history_deg`). Absent: the campaign does not keep it; the reader then accepts
    /// whatever (fixed) length it finds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch_history_points: Option<usize>,
    /// Ascending edges of the traction-ratio classes: class i is edges[i] <= K < edges[i + 1]
    /// (the last class closed); K outside the edges joins the nearest end class.
    #[serde(default = "default_bins")]
    pub traction_ratio_bins: Vec<f64>,
    /// Dotted path of the traction ratio (its column: dots replaced by `_`).
    #[serde(default = "default_k_path")]
    pub traction_ratio_input: String,
    /// Dotted paths of the surrogate's inputs. Absent: every dispersed input column.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// Seed of the 70/20/10 split and of the weight initialisation.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Widths of the hidden ReLU layers (both networks).
    #[serde(default = "default_hidden")]
    pub hidden_layers: Vec<usize>,
    /// Adam step size.
    #[serde(default = "default_lr")]
    pub learning_rate: f64,
    /// Upper bound on full-batch epochs.
    #[serde(default = "default_max_epochs")]
    pub max_epochs: usize,
    /// Early stopping: stop after this many epochs without a lower validation loss, and keep
    /// the weights of the best epoch.
    #[serde(default = "default_patience")]
    pub patience_epochs: usize,
}

fn default_bins() -> Vec<f64> {
    // The seed paper's study range 0.1 <= K <= 4.0, split at its regime changes.
    vec![0.1, 0.5, 1.0, 2.0, 4.0]
}
fn default_k_path() -> String {
    "extraction.traction_ratio".to_string()
}
fn default_seed() -> u64 {
    1
}
fn default_hidden() -> Vec<usize> {
    vec![32, 32]
}
fn default_lr() -> f64 {
    0.01
}
fn default_max_epochs() -> usize {
    3000
}
fn default_patience() -> usize {
    200
}

impl Default for SurrogateSpec {
    fn default() -> Self {
        SurrogateSpec {
            pitch_history_points: None,
            traction_ratio_bins: default_bins(),
            traction_ratio_input: default_k_path(),
            inputs: None,
            seed: default_seed(),
            hidden_layers: default_hidden(),
            learning_rate: default_lr(),
            max_epochs: default_max_epochs(),
            patience_epochs: default_patience(),
        }
    }
}

/// The column name of a dotted path (the campaign's naming rule).
pub fn column_of_path(path: &str) -> String {
    path.replace('.', "_")
}

impl SurrogateSpec {
    /// The `[surrogate]` table of a parsed campaign, checked: `airdrop run` refuses a campaign
    /// whose table the surrogate could not train with before any run starts.
    pub fn of_campaign(spec: &CampaignSpec) -> Result<SurrogateSpec, InputError> {
        SurrogateSpec::from_campaign_toml(&spec.text, &spec.origin)
    }

    /// Read the `[surrogate]` table out of a campaign spec's TOML text (other tables are the
    /// campaign's and ignored here). `origin` names the source in messages.
    pub fn from_campaign_toml(text: &str, origin: &str) -> Result<SurrogateSpec, InputError> {
        let root: toml::Value =
            toml::from_str(text).map_err(|e| InputError::parse(origin, text, &e))?;
        let spec = match root.get("surrogate") {
            None => SurrogateSpec::default(),
            Some(table) => table.clone().try_into().map_err(|e: toml::de::Error| {
                InputError::new(format!("{origin} [surrogate]"), "", e.message().to_string())
            })?,
        };
        spec.validate()?;
        Ok(spec)
    }

    /// Check every value; each refusal names `surrogate.KEY`.
    pub fn validate(&self) -> Result<(), InputError> {
        let b = &self.traction_ratio_bins;
        if b.len() < 3 {
            return Err(InputError::new(
                "surrogate.traction_ratio_bins",
                format!("{b:?}"),
                "needs at least 3 edges (2 classes)",
            ));
        }
        for (i, e) in b.iter().enumerate() {
            check::positive(&format!("surrogate.traction_ratio_bins.{i}"), *e)?;
        }
        if b.windows(2).any(|w| w[1] <= w[0]) {
            return Err(InputError::new(
                "surrogate.traction_ratio_bins",
                format!("{b:?}"),
                "edges must be strictly increasing",
            ));
        }
        if let Some(p) = self.pitch_history_points {
            check_pitch_history_points(p)?;
        }
        if let Some(inputs) = &self.inputs {
            if inputs.is_empty() {
                return Err(InputError::new(
                    "surrogate.inputs",
                    "[]",
                    "needs at least one input (or leave it out: every dispersed input)",
                ));
            }
        }
        if self.hidden_layers.is_empty() || self.hidden_layers.iter().any(|&w| w == 0 || w > 4096) {
            return Err(InputError::new(
                "surrogate.hidden_layers",
                format!("{:?}", self.hidden_layers),
                "needs 1 or more layers, each 1..=4096 wide",
            ));
        }
        check::open("surrogate.learning_rate", self.learning_rate, 0.0, 1.0)?;
        if self.max_epochs == 0 {
            return Err(InputError::new("surrogate.max_epochs", 0, "must be >= 1"));
        }
        if self.patience_epochs == 0 {
            return Err(InputError::new(
                "surrogate.patience_epochs",
                0,
                "must be >= 1",
            ));
        }
        Ok(())
    }

    /// Number of traction-ratio classes.
    pub fn k_classes(&self) -> usize {
        self.traction_ratio_bins.len() - 1
    }

    /// The class of traction ratio `k`.
    pub fn k_class(&self, k: f64) -> usize {
        let b = &self.traction_ratio_bins;
        // Index of the last edge <= k, clamped into 0..classes.
        let above = b.iter().filter(|&&e| e <= k).count();
        above.saturating_sub(1).min(self.k_classes() - 1)
    }

    /// Human label of class `c`, e.g. `[0.5, 1)`.
    pub fn k_class_label(&self, c: usize) -> String {
        let b = &self.traction_ratio_bins;
        let close = if c + 1 == self.k_classes() { "]" } else { ")" };
        format!("[{}, {}{close}", b[c], b[c + 1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_classes_follow_the_edges() {
        let s = SurrogateSpec::default();
        assert_eq!(s.k_classes(), 4);
        // Interior values, edges (left-closed), and the clamped outside values.
        for (k, c) in [
            (0.05, 0),
            (0.1, 0),
            (0.49, 0),
            (0.5, 1),
            (0.99, 1),
            (1.0, 2),
            (1.99, 2),
            (2.0, 3),
            (4.0, 3),
            (7.0, 3),
        ] {
            assert_eq!(s.k_class(k), c, "K = {k}");
        }
        assert_eq!(s.k_class_label(0), "[0.1, 0.5)");
        assert_eq!(s.k_class_label(3), "[2, 4]");
    }

    #[test]
    fn table_is_read_and_checked() {
        let text = "name = \"x\"\n[surrogate]\ntraction_ratio_bins = [0.1, 1.0, 4.0]\npitch_history_points = 32\n";
        let s = SurrogateSpec::from_campaign_toml(text, "spec").unwrap();
        assert_eq!(s.k_classes(), 2);
        assert_eq!(s.pitch_history_points, Some(32));
        let bad = "[surrogate]\ntraction_ratio_bins = [0.1, 1.0, 0.5]\n";
        let e = SurrogateSpec::from_campaign_toml(bad, "spec").unwrap_err();
        assert_eq!(e.path, "surrogate.traction_ratio_bins");
        let unknown = "[surrogate]\ntraction_ratio_binz = [0.1, 1.0, 4.0]\n";
        let e = SurrogateSpec::from_campaign_toml(unknown, "spec").unwrap_err();
        assert!(e.rule.contains("unknown field"), "{e}");
        assert_eq!(
            SurrogateSpec::from_campaign_toml("name = \"x\"\n", "spec").unwrap(),
            SurrogateSpec::default()
        );
    }
}
