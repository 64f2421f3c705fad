//! The `[subset]` and `[importance]` tables of a rare-event campaign.
//!
//! ```toml
//! [campaign]
//! sampler = "subset"               # no runs: runs_per_level x max_levels at most
//! [subset]
//! limit = "danger_clearance_m < 0.05"
//! runs_per_level = 1000            # N (default 1000)
//! p0 = 0.1                         # conditional probability per level (default 0.1)
//! max_levels = 10                  # level 0 included (default 10)
//! proposal_width = 3.4641016151377544   # uniform component proposal (default 2 sqrt 3)
//!
//! [campaign]
//! sampler = "importance"           # runs = N
//! [importance]
//! limit = "danger_clearance_m < 0.05"
//! shift = { "extraction.traction_ratio" = 2.5 }   # standard normal units (default 0)
//! scale = { "extraction.traction_ratio" = 1.0 }   # (default 1)
//! ```

use serde::Deserialize;

use crate::campaign::dim::Dim;
use crate::error::InputError;
use crate::rare::importance::Proposal;
use crate::rare::limit::Limit;
use crate::rare::metropolis::DEFAULT_PROPOSAL_WIDTH;
use crate::rare::subset::Config;

/// Default `N` of `[subset]`.
pub const DEFAULT_RUNS_PER_LEVEL: u64 = 1000;
/// Default `p0`.
pub const DEFAULT_P0: f64 = 0.1;
/// Default `max_levels`.
pub const DEFAULT_MAX_LEVELS: u32 = 10;

/// A validated rare-event method.
#[derive(Clone, Debug, PartialEq)]
pub enum RareSpec {
    Subset { limit: Limit, config: Config },
    Importance { limit: Limit, proposal: Proposal },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSubset {
    limit: String,
    runs_per_level: Option<u64>,
    p0: Option<f64>,
    max_levels: Option<u32>,
    proposal_width: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawImportance {
    limit: String,
    shift: Option<toml::Table>,
    scale: Option<toml::Table>,
}

impl RareSpec {
    pub fn limit(&self) -> &Limit {
        match self {
            RareSpec::Subset { limit, .. } | RareSpec::Importance { limit, .. } => limit,
        }
    }

    /// The text hashed into the spec hash (f64 in shortest round-trip form).
    pub fn canonical(&self) -> String {
        match self {
            RareSpec::Subset { limit, config } => format!(
                "subset limit = {}\nruns_per_level = {}\np0 = {:?}\nmax_levels = {}\nproposal_width = {:?}\n",
                limit.text, config.runs_per_level, config.p0, config.max_levels, config.proposal_width
            ),
            RareSpec::Importance { limit, proposal } => format!(
                "importance limit = {}\nshift = {:?}\nscale = {:?}\n",
                limit.text, proposal.shift, proposal.scale
            ),
        }
    }
}

/// Parse the table of the sampler (`subset` or `importance`); the other table, or either with
/// another sampler, is refused. `None`: not a rare-event campaign.
pub fn parse(
    sampler: &str,
    subset: Option<&toml::Value>,
    importance: Option<&toml::Value>,
    dims: &[Dim],
) -> Result<Option<RareSpec>, InputError> {
    let wrong = |table: &str| {
        InputError::new(
            table,
            "",
            format!(
                "applies to sampler = \"{table}\" only (this campaign's sampler is \"{sampler}\")"
            ),
        )
    };
    match sampler {
        "subset" => {
            if importance.is_some() {
                return Err(wrong("importance"));
            }
            let v = subset.ok_or_else(|| {
                InputError::new(
                    "subset",
                    "(missing)",
                    "sampler = \"subset\" needs a [subset] table with limit = \"FIELD < VALUE\"",
                )
            })?;
            let raw: RawSubset = v.clone().try_into().map_err(|e: toml::de::Error| {
                InputError::new("subset", "", e.message().trim_end().to_string())
            })?;
            let config = Config {
                runs_per_level: raw.runs_per_level.unwrap_or(DEFAULT_RUNS_PER_LEVEL),
                p0: raw.p0.unwrap_or(DEFAULT_P0),
                max_levels: raw.max_levels.unwrap_or(DEFAULT_MAX_LEVELS),
                proposal_width: raw.proposal_width.unwrap_or(DEFAULT_PROPOSAL_WIDTH),
            };
            config.check().map_err(|(key, rule)| {
                let value = match key {
                    "p0" => config.p0.to_string(),
                    "max_levels" => config.max_levels.to_string(),
                    "proposal_width" => config.proposal_width.to_string(),
                    _ => config.runs_per_level.to_string(),
                };
                InputError::new(format!("subset.{key}"), value, rule)
            })?;
            Ok(Some(RareSpec::Subset {
                limit: Limit::parse("subset.limit", &raw.limit)?,
                config,
            }))
        }
        "importance" => {
            if subset.is_some() {
                return Err(wrong("subset"));
            }
            let v = importance.ok_or_else(|| {
                InputError::new("importance", "(missing)", "sampler = \"importance\" needs an [importance] table with limit = \"FIELD < VALUE\"")
            })?;
            let raw: RawImportance = v.clone().try_into().map_err(|e: toml::de::Error| {
                InputError::new("importance", "", e.message().trim_end().to_string())
            })?;
            let per_input =
                |table: Option<&toml::Table>, key: &str, default: f64, positive: bool| {
                    let mut out = vec![default; dims.len()];
                    for (path, value) in table.into_iter().flatten() {
                        let at = format!("importance.{key}.{path}");
                        let i = dims.iter().position(|d| &d.path == path).ok_or_else(|| {
                            InputError::new(&at, value, "is not a dispersed input of this campaign")
                        })?;
                        let x = value
                            .as_float()
                            .or_else(|| value.as_integer().map(|i| i as f64))
                            .filter(|x| x.is_finite() && (!positive || *x > 0.0))
                            .ok_or_else(|| {
                                InputError::new(
                                    &at,
                                    value,
                                    if positive {
                                        "must be a number > 0 (standard normal units)"
                                    } else {
                                        "must be a finite number (standard normal units)"
                                    },
                                )
                            })?;
                        out[i] = x;
                    }
                    Ok::<_, InputError>(out)
                };
            let proposal = Proposal {
                shift: per_input(raw.shift.as_ref(), "shift", 0.0, false)?,
                scale: per_input(raw.scale.as_ref(), "scale", 1.0, true)?,
            };
            Ok(Some(RareSpec::Importance {
                limit: Limit::parse("importance.limit", &raw.limit)?,
                proposal,
            }))
        }
        _ => {
            if subset.is_some() {
                return Err(wrong("subset"));
            }
            if importance.is_some() {
                return Err(wrong("importance"));
            }
            Ok(None)
        }
    }
}
