//! The campaign spec (`campaigns/*-dispersion.toml`): parsed, validated and probed against the
//! model builder before any run starts. Every refusal is an [`InputError`] naming the key, the
//! value and the rule (exit code 2).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::campaign::checksum::hex;
use crate::campaign::dim::Dim;
use crate::campaign::dist::{Distribution, ProbeKind};
use crate::campaign::events::{self, Event};
use crate::campaign::sampling::{Sampler, SamplerKind};
use crate::campaign::stop::StopRule;
use crate::campaign::unit_cube::{MAX_DESIGN_RUNS, SOBOL_MAX_DIMS};
use crate::error::InputError;
use crate::model::Model;
use crate::pitch_history::MAX_PITCH_HISTORY_POINTS;
use crate::rare::spec::RareSpec;
use crate::scenario::{paths, Scenario, HEAVY_CARGO_TOML, MISSILE_LINE_SAIL_TOML};
use crate::summary::SUMMARY_FIELDS;

/// Version of the Parquet schema and file metadata written by campaigns.
pub const SCHEMA_VERSION: u32 = 1;

/// The default campaign built into the binary.
pub const BUILTIN_CAMPAIGN_TOML: &str = include_str!("../../campaigns/heavy-cargo-dispersion.toml");
const BUILTIN_ORIGIN: &str = "built-in heavy-cargo-dispersion.toml";

/// Scenario files a built-in campaign may name (it has no directory to resolve them against).
const BUILTIN_SCENARIOS: &[(&str, &str)] = &[
    ("heavy-cargo.toml", HEAVY_CARGO_TOML),
    ("missile-line-sail.toml", MISSILE_LINE_SAIL_TOML),
];

/// Default decimation of kept traces: every 10th step and every event (heavy cargo: 20 ms in
/// phase 1, 1 ms in phase 2; a chart's pixel spans more than that).
pub const DEFAULT_TRACE_EVERY_STEPS: u64 = 10;

/// The longest campaign name (ASCII): `out/<name>-dry-run` stays inside a 255-byte file name.
pub const MAX_NAME_CHARS: usize = 200;

/// Default number of rows per Parquet part: a 10^7-run campaign is about 300 files.
pub const DEFAULT_ROWS_PER_PART: u64 = 32_768;
/// Default and bounds of `[output] part_max_age_s`: a part is written at the latest this long
/// after its first row finished (five minutes: what a crash may cost).
pub const DEFAULT_PART_MAX_AGE_S: f64 = 300.0;
pub const MIN_PART_MAX_AGE_S: f64 = 0.001;
pub const MAX_PART_MAX_AGE_S: f64 = 86_400.0;

/// Output options of `[output]`.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputOptions {
    /// Default output directory (relative to the working directory); `out/<name>` if absent.
    pub dir: Option<PathBuf>,
    pub rows_per_part: u64,
    /// A part is also written once its first row is this old, so a crash loses at most this
    /// much work however slow the runs are.
    pub part_max_age: std::time::Duration,
    /// The parts' compression codec.
    pub compression: Compression,
    /// Write each run's trace to `DIR.traces/run-<run_id>.parquet` (`simulate --trace` format),
    /// every `trace_every_steps` steps and every event; `None`: no traces.
    pub trace_every_steps: Option<usize>,
}

/// What the command line changes in a campaign (`airdrop run SPEC --runs N --set PATH=VALUE`):
/// recorded in the file metadata (`airdrop.overrides`) beside the spec text.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Overrides {
    /// Replaces `campaign.runs` (`--runs N`, or `--set campaign.runs=N`).
    pub runs: Option<u64>,
    /// `PATH=VALUE` assignments on the base scenario, in order (every run gets them).
    pub set: Vec<String>,
}

impl Overrides {
    pub fn is_empty(&self) -> bool {
        self.runs.is_none() && self.set.is_empty()
    }
}

/// How parts are compressed (`[output] compression`). It does not change the rows, so it is not
/// in the spec hash.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    /// Zstandard at its default level: small files that every Parquet reader opens.
    #[default]
    Zstd,
    /// Uncompressed.
    None,
}

/// A validated campaign.
#[derive(Clone, Debug)]
pub struct CampaignSpec {
    pub name: String,
    pub runs: u64,
    pub seed: u64,
    pub sampler: SamplerKind,
    /// Sobol only: Owen scrambling (default true).
    pub scramble: bool,
    /// Saltelli only: the BA_i matrices for second-order indices (default false).
    pub second_order: bool,
    /// The base scenario, resolved (a file or the inline `[scenario]`).
    pub base: Scenario,
    /// Dispersed inputs, sorted by path (this order is the dimension order).
    pub dims: Vec<Dim>,
    pub output: OutputOptions,
    /// `[surrogate] pitch_history_points`: keep each run's phase-1 pitch history on this many
    /// points of normalised time (the column `pitch_history_deg`). The table's other keys steer
    /// the surrogate's training; the surrogate reads them from `text`.
    pub pitch_history_points: Option<usize>,
    /// `[events]`, sorted by name (the column order).
    pub events: Vec<Event>,
    /// `[stop]`: adaptive stopping (then `runs` is its `max_runs`).
    pub stop: Option<StopRule>,
    /// `[subset]` or `[importance]`: a rare-event campaign (then, for subset, `runs` is the most
    /// runs its levels can take).
    pub rare: Option<RareSpec>,
    /// The campaign file exactly as given.
    pub text: String,
    /// Where it came from (file path or "built-in ...").
    pub origin: String,
    /// The command line's changes (already applied to `runs` and `base`).
    pub overrides: Overrides,
    /// SHA-256 (hex) of everything that determines the rows; see [`CampaignSpec::canonical`].
    pub hash: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    campaign: RawCampaign,
    #[serde(default)]
    output: Option<RawOutput>,
    #[serde(default)]
    dispersion: Option<toml::Table>,
    #[serde(default)]
    scenario: Option<toml::Value>,
    #[serde(default)]
    events: Option<toml::Table>,
    #[serde(default)]
    stop: Option<toml::Value>,
    #[serde(default)]
    subset: Option<toml::Value>,
    #[serde(default)]
    importance: Option<toml::Value>,
    /// The campaign reads `pitch_history_points`; the other keys are the surrogate's.
    #[serde(default)]
    surrogate: Option<toml::Table>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCampaign {
    name: String,
    runs: Option<u64>,
    seed: u64,
    sampler: SamplerKind,
    scramble: Option<bool>,
    scenario: Option<String>,
    /// Saltelli only: N, the number of base points.
    base_points: Option<u64>,
    /// Saltelli only.
    second_order: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    dir: Option<String>,
    rows_per_part: Option<u64>,
    part_max_age_s: Option<f64>,
    compression: Option<Compression>,
    keep_traces: Option<bool>,
    trace_every_steps: Option<u64>,
}

impl CampaignSpec {
    /// Read and validate a campaign file; a relative `campaign.scenario` is resolved against the
    /// file's directory.
    pub fn from_file(path: &Path) -> Result<CampaignSpec, InputError> {
        CampaignSpec::from_file_with(path, &Overrides::default())
    }

    /// [`CampaignSpec::from_file`] with the command line's changes.
    pub fn from_file_with(path: &Path, ov: &Overrides) -> Result<CampaignSpec, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            InputError::new(
                path.display().to_string(),
                "",
                format!("cannot be read: {e}"),
            )
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        CampaignSpec::parse_with(&text, &path.display().to_string(), Some(dir), ov)
    }

    /// The built-in default campaign (heavy-cargo dispersion).
    pub fn builtin() -> Result<CampaignSpec, InputError> {
        CampaignSpec::builtin_with(&Overrides::default())
    }

    /// [`CampaignSpec::builtin`] with the command line's changes.
    pub fn builtin_with(ov: &Overrides) -> Result<CampaignSpec, InputError> {
        CampaignSpec::parse_with(BUILTIN_CAMPAIGN_TOML, BUILTIN_ORIGIN, None, ov)
    }

    /// Parse and validate. `base_dir` resolves `campaign.scenario`; `None` resolves it among the
    /// built-in scenario files.
    pub fn parse(
        text: &str,
        origin: &str,
        base_dir: Option<&Path>,
    ) -> Result<CampaignSpec, InputError> {
        CampaignSpec::parse_with(text, origin, base_dir, &Overrides::default())
    }

    /// [`CampaignSpec::parse`], then the command line's changes: `--set` assignments on the
    /// base scenario (a dispersed path is refused: the sampler would overwrite it;
    /// `campaign.runs` is `--runs`), and the run count.
    pub fn parse_with(
        text: &str,
        origin: &str,
        base_dir: Option<&Path>,
        ov: &Overrides,
    ) -> Result<CampaignSpec, InputError> {
        let mut raw: RawSpec =
            toml::from_str(text).map_err(|e| InputError::parse(origin, text, &e))?;
        let mut ov = ov.clone();
        let mut scenario_sets = Vec::new();
        for a in &ov.set {
            let (path, value) = paths::split_assignment(a)?;
            if path == "campaign.runs" {
                let n: u64 = value.parse().map_err(|_| {
                    InputError::new("--set campaign.runs", value, "must be a whole number")
                })?;
                if ov.runs.is_some_and(|r| r != n) {
                    return Err(InputError::new(
                        "--set campaign.runs",
                        n,
                        "contradicts --runs; give one of them",
                    ));
                }
                ov.runs = Some(n);
            } else if path.starts_with("campaign.") {
                return Err(InputError::new(
                    format!("--set {path}"),
                    value,
                    "of the [campaign] table only campaign.runs can be set from the command line",
                ));
            } else {
                scenario_sets.push((path.to_string(), value.to_string()));
            }
        }
        let events = events::parse_table(raw.events.as_ref())?;
        let stop = match &raw.stop {
            None => None,
            Some(v) => {
                if let Some(r) = raw.campaign.runs {
                    return Err(InputError::new(
                        "campaign.runs",
                        r,
                        "with [stop] the run count is stop.max_runs (--runs N replaces it)",
                    ));
                }
                if !matches!(
                    raw.campaign.sampler,
                    SamplerKind::Random | SamplerKind::Sobol
                ) {
                    return Err(InputError::new(
                        "stop",
                        "",
                        format!(
                            "adaptive stopping needs a design whose first runs do not depend on the total: sampler = \"random\" or \"sobol\", not \"{}\"",
                            raw.campaign.sampler.as_str()
                        ),
                    ));
                }
                let rule = StopRule::parse(v, &events, ov.runs)?;
                raw.campaign.runs = Some(rule.max_runs);
                Some(rule)
            }
        };
        if let Some(r) = ov.runs {
            raw.campaign.runs = Some(r);
        }
        let c = &raw.campaign;
        if c.name.is_empty()
            || c.name.len() > MAX_NAME_CHARS
            || !c
                .name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
            || c.name.starts_with('.')
        {
            return Err(InputError::new(
                "campaign.name",
                &c.name,
                format!(
                    "must be 1 to {MAX_NAME_CHARS} letters, digits, '-', '_' or '.' (it names the \
                     output directory, within a file system's 255-byte name limit)"
                ),
            ));
        }
        if let (Some(scramble), false) = (c.scramble, c.sampler == SamplerKind::Sobol) {
            return Err(InputError::new(
                "campaign.scramble",
                scramble,
                "applies to sampler = \"sobol\" only",
            ));
        }
        if c.sampler != SamplerKind::Saltelli {
            for (key, given) in [
                ("campaign.base_points", c.base_points.map(|n| n.to_string())),
                (
                    "campaign.second_order",
                    c.second_order.map(|b| b.to_string()),
                ),
            ] {
                if let Some(v) = given {
                    return Err(InputError::new(
                        key,
                        v,
                        "applies to sampler = \"saltelli\" only",
                    ));
                }
            }
        }
        let mut base = resolve_base(&raw, origin, base_dir)?;
        for (path, value) in &scenario_sets {
            base = paths::set_from_str(&base, path, value)?;
        }
        let dims = parse_dims(raw.dispersion.as_ref(), &base, c.sampler)?;
        if let Some((path, value)) = scenario_sets
            .iter()
            .find(|(p, _)| dims.iter().any(|d| &d.path == p))
        {
            return Err(InputError::new(
                format!("--set {path}"),
                value,
                "is dispersed by this campaign (its sampler sets it in every run): --set changes the base scenario's undispersed values",
            ));
        }
        let rare = crate::rare::spec::parse(
            c.sampler.as_str(),
            raw.subset.as_ref(),
            raw.importance.as_ref(),
            &dims,
        )?;
        let runs = match &rare {
            Some(RareSpec::Subset { config, .. }) => match c.runs {
                Some(r) => {
                    return Err(InputError::new(
                        "campaign.runs",
                        r,
                        "with sampler = \"subset\" the run count is set by [subset]: runs_per_level per level, up to max_levels levels",
                    ))
                }
                None => config.max_runs(),
            },
            _ => check_runs(c, &dims)?,
        };

        let out = raw.output.as_ref();
        let rows_per_part = out
            .and_then(|o| o.rows_per_part)
            .unwrap_or(DEFAULT_ROWS_PER_PART);
        if !(1..=65_536).contains(&rows_per_part) {
            return Err(InputError::new(
                "output.rows_per_part",
                rows_per_part,
                "must lie in [1, 65536] (a part's rows are held in memory)",
            ));
        }
        let part_max_age_s = out
            .and_then(|o| o.part_max_age_s)
            .unwrap_or(DEFAULT_PART_MAX_AGE_S);
        if !(MIN_PART_MAX_AGE_S..=MAX_PART_MAX_AGE_S).contains(&part_max_age_s) {
            return Err(InputError::new(
                "output.part_max_age_s",
                part_max_age_s,
                format!(
                    "must lie in [{MIN_PART_MAX_AGE_S}, {MAX_PART_MAX_AGE_S}] seconds (the \
                     longest a finished row waits in memory before its part is written)"
                ),
            ));
        }
        let dir = out.and_then(|o| o.dir.as_ref()).map(PathBuf::from);
        let keep_traces = out.and_then(|o| o.keep_traces).unwrap_or(false);
        let trace_every = out.and_then(|o| o.trace_every_steps);
        let trace_every_steps = match (keep_traces, trace_every) {
            (false, Some(n)) => {
                return Err(InputError::new(
                    "output.trace_every_steps",
                    n,
                    "applies only with keep_traces = true",
                ))
            }
            (true, Some(n)) if !(1..=1_000_000).contains(&n) => {
                return Err(InputError::new(
                    "output.trace_every_steps",
                    n,
                    "must lie in [1, 1000000]",
                ))
            }
            (true, n) => Some(n.unwrap_or(DEFAULT_TRACE_EVERY_STEPS) as usize),
            (false, None) => None,
        };
        let pitch_history_points = pitch_history_points(raw.surrogate.as_ref())?;

        probe(&base, &dims)?;

        let mut spec = CampaignSpec {
            name: c.name.clone(),
            runs,
            seed: c.seed,
            sampler: c.sampler,
            scramble: c.scramble.unwrap_or(true),
            second_order: c.second_order.unwrap_or(false),
            base,
            dims,
            output: OutputOptions {
                dir,
                rows_per_part,
                part_max_age: std::time::Duration::from_secs_f64(part_max_age_s),
                compression: out.and_then(|o| o.compression).unwrap_or_default(),
                trace_every_steps,
            },
            pitch_history_points,
            events,
            stop,
            rare,
            text: text.to_string(),
            origin: origin.to_string(),
            overrides: ov,
            hash: String::new(),
        };
        spec.hash = hex(&Sha256::digest(spec.canonical().as_bytes()));
        Ok(spec)
    }

    /// The text hashed into `spec_hash`: the sampler, the run count where the design depends on
    /// it (LHS, grid), seed, how random and LHS draws are keyed, scrambling, the resolved base scenario (with `--set` applied), each
    /// dispersion (f64 in shortest round-trip form) and the events. Comments, the name and the
    /// output options do not change results, so they are left out: resuming after editing them
    /// is allowed. A random or Sobol design's first N points do not depend on the total, so its
    /// run count is left out too: such a campaign grows with `--resume --runs M`.
    pub fn canonical(&self) -> String {
        let mut s = format!(
            "airdrop-campaign schema {SCHEMA_VERSION}\nsampler = {}\n",
            self.sampler.as_str(),
        );
        if !self.can_grow() {
            s.push_str(&format!("runs = {}\n", self.runs));
        }
        s.push_str(&format!("seed = {}\n", self.seed));
        // Random and LHS draws are keyed by each input's path (common random numbers): how the
        // rows were drawn is part of what the hash identifies.
        if matches!(self.sampler, SamplerKind::Random | SamplerKind::Lhs) {
            s.push_str("draws = keyed by path\n");
        }
        if self.sampler == SamplerKind::Sobol {
            s.push_str(&format!("scramble = {}\n", self.scramble));
        }
        if self.sampler == SamplerKind::Saltelli {
            s.push_str(&format!("second_order = {}\n", self.second_order));
        }
        for d in &self.dims {
            s.push_str(&format!("dim {} = {:?}\n", d.path, d.dist));
        }
        // The pitch history is a column of the rows (absent: the hash of a campaign without
        // it is unchanged). The other [surrogate] keys only steer training.
        if let Some(p) = self.pitch_history_points {
            s.push_str(&format!("pitch_history_points = {p}\n"));
        }
        // Events are columns of the rows (none: the hash of a campaign without them is unchanged).
        for e in &self.events {
            s.push_str(&format!("event {} = {}\n", e.name, e.text));
        }
        if let Some(r) = &self.rare {
            s.push_str(&r.canonical());
        }
        s.push_str("[base scenario]\n");
        s.push_str(&self.base.to_toml_string());
        s
    }

    /// Whether the design's first N points are independent of the total (random, Sobol), so a
    /// complete campaign can be extended.
    pub fn can_grow(&self) -> bool {
        matches!(
            self.sampler,
            SamplerKind::Random | SamplerKind::Sobol | SamplerKind::Importance
        )
    }

    /// Why this campaign cannot grow (None when it can).
    pub fn why_not_grow(&self) -> Option<&'static str> {
        match self.sampler {
            SamplerKind::Random | SamplerKind::Sobol | SamplerKind::Importance => None,
            SamplerKind::Subset => Some(
                "a subset simulation's run count is set by [subset] (runs_per_level, max_levels): change them and run it in another directory",
            ),
            SamplerKind::Lhs => Some(
                "a Latin hypercube's strata are 1/runs wide, so every draw depends on the run count: \
                 an LHS campaign cannot grow (run the larger one in another directory, or use sampler = \"random\" or \"sobol\")",
            ),
            SamplerKind::Saltelli => Some(
                "a Saltelli design's run count is base_points times (inputs + 2), or (2 inputs + 2) with second_order: it cannot grow (run one with more base_points in another directory)",
            ),
            SamplerKind::Grid => Some(
                "a grid's run count is the product of its axis lengths: it cannot grow (change the axes and run it in another directory)",
            ),
        }
    }

    /// The spec hash this campaign would have with `runs` runs.
    pub fn hash_with_runs(&self, runs: u64) -> String {
        let mut other = self.clone();
        other.runs = runs;
        hex(&Sha256::digest(other.canonical().as_bytes()))
    }

    /// The first 8 hex digits of the hash (in file names).
    pub fn hash8(&self) -> &str {
        &self.hash[..8]
    }

    pub fn sampler(&self) -> Sampler {
        let s = Sampler::new(
            self.sampler,
            self.runs,
            self.seed,
            self.scramble,
            self.dims
                .iter()
                .map(|d| (d.path.clone(), d.dist.clone()))
                .collect(),
        );
        let s = match &self.rare {
            Some(RareSpec::Importance { proposal, .. }) => s.with_proposal(proposal.clone()),
            _ => s,
        };
        if self.sampler == SamplerKind::Saltelli {
            s.with_saltelli(self.second_order)
        } else {
            s
        }
    }

    /// The Saltelli design's layout (sampler = "saltelli").
    pub fn saltelli_layout(&self) -> Option<crate::sensitivity::sobol::Layout> {
        (self.sampler == SamplerKind::Saltelli).then_some(crate::sensitivity::sobol::Layout {
            d: self.dims.len(),
            second_order: self.second_order,
        })
    }

    /// The default output directory: `[output] dir`, else `out/<name>`.
    pub fn default_out_dir(&self) -> PathBuf {
        self.output
            .dir
            .clone()
            .unwrap_or_else(|| Path::new("out").join(&self.name))
    }

    /// The scenario of one run: the base with each dispersed path set (the single path mechanism).
    pub fn scenario_for(&self, inputs: &[f64]) -> Result<Scenario, InputError> {
        apply(
            &self.base,
            self.dims.iter().map(|d| d.path.as_str()),
            inputs,
        )
    }
}

/// Set `paths` to `values` on `base`.
pub fn apply<'a>(
    base: &Scenario,
    paths_: impl Iterator<Item = &'a str>,
    values: &[f64],
) -> Result<Scenario, InputError> {
    let mut s = base.clone();
    for (p, v) in paths_.zip(values) {
        s = paths::set_f64(&s, p, *v)?;
    }
    Ok(s)
}

fn resolve_base(
    raw: &RawSpec,
    origin: &str,
    base_dir: Option<&Path>,
) -> Result<Scenario, InputError> {
    match (&raw.campaign.scenario, &raw.scenario) {
        (Some(_), Some(_)) | (None, None) => Err(InputError::new(
            "campaign.scenario",
            raw.campaign.scenario.as_deref().unwrap_or("(absent)"),
            "give exactly one of campaign.scenario (a scenario file) and an inline [scenario] table",
        )),
        (None, Some(v)) => Scenario::from_toml_value(v.clone()).map_err(|e| {
            InputError::new(
                format!("{origin}: [scenario]"),
                "",
                e.to_string().trim_end().to_string(),
            )
        }),
        (Some(file), None) => {
            let (text, shown) = match base_dir {
                Some(dir) => {
                    let p = dir.join(file);
                    let text = std::fs::read_to_string(&p).map_err(|e| {
                        InputError::new("campaign.scenario", p.display(), format!("cannot be read: {e}"))
                    })?;
                    (text, p.display().to_string())
                }
                None => {
                    let found = BUILTIN_SCENARIOS.iter().find(|(n, _)| *n == file.as_str());
                    let (_, t) = found.ok_or_else(|| {
                        InputError::new(
                            "campaign.scenario",
                            file,
                            "a built-in campaign can name heavy-cargo.toml or missile-line-sail.toml",
                        )
                    })?;
                    (t.to_string(), format!("built-in {file}"))
                }
            };
            Scenario::from_toml_str(&text, &shown)
        }
    }
}

/// Flatten `[dispersion]`: a key is a dotted path, quoted (`"bay.friction" = {...}`) or as TOML
/// dotted keys (`bay.friction = {...}`, i.e. nested tables); a leaf is a table with `dist`.
fn flatten(
    table: &toml::Table,
    prefix: &str,
    out: &mut BTreeMap<String, toml::Value>,
) -> Result<(), InputError> {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) if t.contains_key("dist") => {
                if out.insert(path.clone(), v.clone()).is_some() {
                    return Err(InputError::new(
                        format!("dispersion.{path}"),
                        "",
                        "is dispersed twice",
                    ));
                }
            }
            toml::Value::Table(t) => flatten(t, &path, out)?,
            other => return Err(InputError::new(
                format!("dispersion.{path}"),
                other,
                "expected a distribution table, e.g. { dist = \"uniform\", low = 0.1, high = 0.2 }",
            )),
        }
    }
    Ok(())
}

fn is_integer_field(s: &Scenario, path: &str) -> bool {
    let root = toml::Value::try_from(s).expect("a scenario always serializes");
    let mut node = &root;
    for part in path.split('.') {
        node = match node {
            toml::Value::Table(t) => match t.get(part) {
                Some(n) => n,
                None => return false,
            },
            toml::Value::Array(a) => match part.parse::<usize>().ok().and_then(|i| a.get(i)) {
                Some(n) => n,
                None => return false,
            },
            _ => return false,
        };
    }
    matches!(node, toml::Value::Integer(_))
}

/// The unit of a scenario key from its suffix (docs/model.md keys carry their unit).
pub fn unit_of(path: &str) -> &'static str {
    let key = path
        .rsplit('.')
        .find(|p| p.parse::<usize>().is_err())
        .unwrap_or(path);
    let suffix = key.rsplit('_').next().unwrap_or("");
    if key == suffix {
        return "";
    }
    match suffix {
        "m" => "m",
        "kg" => "kg",
        "s" => "s",
        "n" => "N",
        "mps" => "m/s",
        "mps2" => "m/s^2",
        "deg" => "deg",
        "dps" => "deg/s",
        "kmh" => "km/h",
        "m2" => "m^2",
        "kgm2" => "kg m^2",
        "kgm3" => "kg/m^3",
        _ => "",
    }
}

fn parse_dims(
    table: Option<&toml::Table>,
    base: &Scenario,
    sampler: SamplerKind,
) -> Result<Vec<Dim>, InputError> {
    let mut flat = BTreeMap::new();
    if let Some(t) = table {
        flatten(t, "", &mut flat)?;
    }
    let mut dims = Vec::new();
    let mut columns: BTreeMap<String, String> = SUMMARY_FIELDS
        .iter()
        .map(|f| (f.name.to_string(), format!("summary field {}", f.name)))
        .collect();
    for name in ["run_id", "seed", crate::pitch_history::PITCH_COLUMN] {
        columns.insert(name.to_string(), format!("column {name}"));
    }
    for (path, value) in flat {
        let key = format!("dispersion.{path}");
        let dist: Distribution = value.clone().try_into().map_err(|e: toml::de::Error| {
            InputError::new(&key, &value, e.message().trim_end().to_string())
        })?;
        dist.validate(&key)?;
        paths::check_numeric_path(base, &path)?;
        let shown = dist.describe();
        let grid_ok = matches!(
            dist,
            Distribution::Linspace { .. }
                | Distribution::Fixed { .. }
                | Distribution::Choice { weights: None, .. }
        );
        if sampler == SamplerKind::Grid && !grid_ok {
            return Err(InputError::new(
                &key,
                &shown,
                "sampler = \"grid\" takes linspace, fixed or unweighted choice axes",
            ));
        }
        if sampler != SamplerKind::Grid && matches!(dist, Distribution::Linspace { .. }) {
            return Err(InputError::new(
                &key,
                &shown,
                "linspace is for sampler = \"grid\" (use uniform, or choice for discrete values)",
            ));
        }
        if is_integer_field(base, &path)
            && !matches!(
                dist,
                Distribution::Fixed { .. }
                    | Distribution::Choice { .. }
                    | Distribution::Linspace { .. }
            )
        {
            return Err(InputError::new(
                &key,
                &shown,
                "is an integer field: use fixed, choice or linspace with whole values",
            ));
        }
        let column = path.replace('.', "_");
        if let Some(other) = columns.insert(column.clone(), format!("dispersion.{path}")) {
            return Err(InputError::new(
                &key,
                &shown,
                format!("its column name {column} is already taken by {other}"),
            ));
        }
        dims.push(Dim {
            unit: unit_of(&path).to_string(),
            path,
            column,
            dist,
        });
    }
    if sampler == SamplerKind::Sobol && dims.len() > SOBOL_MAX_DIMS {
        return Err(InputError::new(
            "dispersion",
            dims.len(),
            format!("sampler = \"sobol\" supports at most {SOBOL_MAX_DIMS} dispersed inputs"),
        ));
    }
    Ok(dims)
}

fn check_runs(c: &RawCampaign, dims: &[Dim]) -> Result<u64, InputError> {
    if c.sampler == SamplerKind::Grid {
        let dists: Vec<Distribution> = dims.iter().map(|d| d.dist.clone()).collect();
        let size = Sampler::grid_size(&dists).unwrap_or(u64::MAX);
        if size > MAX_DESIGN_RUNS {
            return Err(InputError::new(
                "dispersion",
                size,
                format!("a grid may have at most {MAX_DESIGN_RUNS} points"),
            ));
        }
        if let Some(r) = c.runs {
            if r != size {
                return Err(InputError::new(
                    "campaign.runs",
                    r,
                    format!("a grid has exactly the product of its axis lengths, {size} runs (or omit runs)"),
                ));
            }
        }
        return Ok(size);
    }
    if c.sampler == SamplerKind::Saltelli {
        return saltelli_runs(c, dims);
    }
    let runs = c.runs.ok_or_else(|| {
        InputError::new("campaign.runs", "(missing)", "is required for this sampler")
    })?;
    if !(1..=MAX_DESIGN_RUNS).contains(&runs) {
        return Err(InputError::new(
            "campaign.runs",
            runs,
            format!("must lie in [1, {MAX_DESIGN_RUNS}]"),
        ));
    }
    Ok(runs)
}

/// The run count of a Saltelli design: base_points (N) times the runs per base point.
fn saltelli_runs(c: &RawCampaign, dims: &[Dim]) -> Result<u64, InputError> {
    use crate::campaign::saltelli::{Design, MAX_INPUTS};
    if dims.is_empty() || dims.len() > MAX_INPUTS {
        return Err(InputError::new(
            "dispersion",
            dims.len(),
            format!("sampler = \"saltelli\" takes 1 to {MAX_INPUTS} dispersed inputs (2 per Sobol' dimension of 256)"),
        ));
    }
    let n = c.base_points.ok_or_else(|| {
        InputError::new(
            "campaign.base_points",
            "(missing)",
            "is required for sampler = \"saltelli\" (the number N of base points; the campaign has N (d + 2) runs)",
        )
    })?;
    if !(2..=u32::MAX as u64).contains(&n) {
        return Err(InputError::new(
            "campaign.base_points",
            n,
            format!("must lie in [2, {}]", u32::MAX),
        ));
    }
    let layout = crate::sensitivity::sobol::Layout {
        d: dims.len(),
        second_order: c.second_order.unwrap_or(false),
    };
    let runs = Design::runs_for(layout, n).filter(|r| *r <= MAX_DESIGN_RUNS);
    let Some(runs) = runs else {
        return Err(InputError::new(
            "campaign.base_points",
            n,
            format!(
                "gives more than {MAX_DESIGN_RUNS} runs ({} per base point)",
                layout.stride()
            ),
        ));
    };
    if let Some(r) = c.runs.filter(|r| *r != runs) {
        return Err(InputError::new(
            "campaign.runs",
            r,
            format!(
                "a Saltelli design of {n} base points and {} inputs has exactly {runs} runs ({} per base point; or omit runs)",
                dims.len(),
                layout.stride()
            ),
        ));
    }
    Ok(runs)
}

/// A value of each distribution inside its support (for the reference point of the probes).
fn typical(d: &Distribution) -> f64 {
    match d {
        Distribution::Linspace { start, .. } => *start,
        Distribution::Choice { values, .. } => values[0],
        _ => d.quantile(0.5),
    }
}

/// `[surrogate] pitch_history_points` (absent: the campaign keeps no pitch history). The rest of
/// the `[surrogate]` table is the surrogate's, which checks it before a campaign runs.
fn pitch_history_points(surrogate: Option<&toml::Table>) -> Result<Option<usize>, InputError> {
    let Some(v) = surrogate.and_then(|t| t.get("pitch_history_points")) else {
        return Ok(None);
    };
    let p = v
        .as_integer()
        .and_then(|p| usize::try_from(p).ok())
        .ok_or_else(|| {
            InputError::new(
                "surrogate.pitch_history_points",
                v,
                format!("must be a whole number in [2, {MAX_PITCH_HISTORY_POINTS}]"),
            )
        })?;
    check_pitch_history_points(p)?;
    Ok(Some(p))
}

/// The rule on the number of points of a kept pitch history.
pub fn check_pitch_history_points(p: usize) -> Result<(), InputError> {
    if (2..=MAX_PITCH_HISTORY_POINTS).contains(&p) {
        return Ok(());
    }
    Err(InputError::new(
        "surrogate.pitch_history_points",
        p,
        format!(
            "must lie in [2, {MAX_PITCH_HISTORY_POINTS}] (a run's history is held in memory and \
             written on its row)"
        ),
    ))
}

/// Refuse distributions that can produce values the model refuses: from a reference scenario
/// (every dispersed path at a typical value), each dimension's probes are set in turn and the
/// model is built. An unbounded side is probed at +-1e30: if the builder refuses it, the
/// parameter is bounded there and the distribution is not.
fn probe(base: &Scenario, dims: &[Dim]) -> Result<(), InputError> {
    let typical_values: Vec<f64> = dims.iter().map(|d| typical(&d.dist)).collect();
    let reference = apply(base, dims.iter().map(|d| d.path.as_str()), &typical_values)?;
    Model::build(&reference).map_err(|e| match dims.iter().position(|d| d.path == e.path) {
        Some(i) => InputError::new(
            format!("dispersion.{}", dims[i].path),
            dims[i].dist.describe(),
            format!(
                "its typical value {} is refused by the model ({} {})",
                typical_values[i], e.path, e.rule
            ),
        ),
        None => InputError::new(
            "campaign.scenario",
            "(the base scenario with the dispersed inputs at typical values)",
            format!("is refused by the model: {e}"),
        ),
    })?;
    for d in dims {
        for (v, kind) in d.dist.probes() {
            let verdict = paths::set_f64(&reference, &d.path, v).and_then(|s| Model::build(&s));
            if let Err(e) = verdict {
                let shown = if v != 0.0 && (v.abs() >= 1e15 || v.abs() < 1e-4) {
                    format!("{v:e}")
                } else {
                    v.to_string()
                };
                let what = match kind {
                    ProbeKind::Attained => format!("can produce {shown}"),
                    ProbeKind::Unbounded => format!(
                        "is unbounded {} (probed at {shown})",
                        if v > 0.0 && v < 1.0 {
                            "towards 0"
                        } else if v > 0.0 {
                            "above"
                        } else {
                            "below"
                        }
                    ),
                };
                // The refusal's own value is the probe; its path and rule say why.
                let why = if e.path == d.path {
                    format!("{} {}", e.path, e.rule)
                } else {
                    e.to_string()
                };
                return Err(InputError::new(
                    format!("dispersion.{}", d.path),
                    d.dist.describe(),
                    format!(
                        "{what}, which the model refuses ({why}); bound the distribution inside \
                         the parameter's domain (e.g. truncated_normal with low/high, or uniform)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "[campaign]\nname = \"t\"\nruns = 10\nseed = 1\nsampler = \"random\"\nscenario = \"heavy-cargo.toml\"\n";

    fn parse(extra: &str) -> Result<CampaignSpec, InputError> {
        CampaignSpec::parse(&format!("{HEAD}{extra}"), "test", None)
    }

    #[test]
    fn builtin_campaign_is_valid() {
        let s = CampaignSpec::builtin().unwrap();
        assert_eq!(s.name, "heavy-cargo-dispersion");
        assert!(s.dims.len() >= 6);
        assert_eq!(s.hash.len(), 64);
    }

    #[test]
    fn both_key_styles_name_the_same_path() {
        let a = parse(
            "[dispersion]\n\"bay.friction\" = { dist = \"uniform\", low = 0.05, high = 0.1 }\n",
        )
        .unwrap();
        let b =
            parse("[dispersion]\nbay.friction = { dist = \"uniform\", low = 0.05, high = 0.1 }\n")
                .unwrap();
        assert_eq!(a.dims, b.dims);
        assert_eq!(a.dims[0].column, "bay_friction");
        assert_eq!(a.hash, b.hash);
    }

    #[test]
    fn refusals_name_path_value_and_rule() {
        let cases = [
            ("[dispersion]\n\"bay.frictoin\" = { dist = \"uniform\", low = 0.05, high = 0.1 }\n", "bay.frictoin", "unknown path"),
            ("[dispersion]\n\"bay.friction\" = { dist = \"normal\", mean = 0.1, sigma = -0.1 }\n", "dispersion.bay.friction", "sigma must be >= 0"),
            ("[dispersion]\n\"bay.friction\" = { dist = \"uniform\", low = 0.2, high = 0.1 }\n", "dispersion.bay.friction", "low must be < high"),
            ("[dispersion]\n\"bay.friction\" = { dist = \"choice\", values = [0.1, 0.2], weights = [0.0, 0.0] }\n", "dispersion.bay.friction", "sum to a positive"),
            ("[dispersion]\n\"bay.friction\" = { dist = \"uniform\", low = 0.05, hi = 0.15 }\n", "dispersion.bay.friction", "unknown field"),
            ("[dispersion]\n\"bay.friction\" = { dist = \"gaussian\", mean = 0.1, sigma = 0.1 }\n", "dispersion.bay.friction", "unknown variant"),
            ("[dispersion]\n\"line.segments\" = { dist = \"uniform\", low = 10, high = 30 }\n", "dispersion.line.segments", "integer field"),
            ("[dispersion]\n\"bay.friction\" = { dist = \"linspace\", start = 0.1, stop = 0.2, num = 3 }\n", "dispersion.bay.friction", "linspace is for"),
            // Unbounded below on a quantity the model bounds (the wind amplitude is >= 0).
            ("[dispersion]\n\"wind.gust_max_mps\" = { dist = \"normal\", mean = 5.0, sigma = 2.0 }\n", "dispersion.wind.gust_max_mps", "unbounded below"),
            // A support end outside the model's rule.
            ("[dispersion]\n\"wind.random_max_mps\" = { dist = \"uniform\", low = -1.0, high = 1.0 }\n", "dispersion.wind.random_max_mps", "can produce -1"),
            ("[dispersion]\n\"environment.drop_altitude_m\" = { dist = \"lognormal\", mu = 6.0, sigma = 0.1 }\n", "dispersion.environment.drop_altitude_m", "unbounded above"),
        ];
        for (toml, path, rule) in cases {
            let e = parse(toml).unwrap_err();
            assert!(e.path.contains(path), "{toml}: path {} ({e})", e.path);
            assert!(e.rule.contains(rule), "{toml}: rule {} ({e})", e.rule);
        }
        let e = CampaignSpec::parse(
            "[campaign]\nname = \"t\"\nseed = 1\nsampler = \"random\"\nscenario = \"heavy-cargo.toml\"\n",
            "test",
            None,
        )
        .unwrap_err();
        assert_eq!(e.path, "campaign.runs");
    }

    #[test]
    fn grid_size_and_runs() {
        let s = CampaignSpec::parse(
            "[campaign]\nname = \"g\"\nseed = 1\nsampler = \"grid\"\nscenario = \"heavy-cargo.toml\"\n\
             [dispersion]\n\"extraction.traction_ratio\" = { dist = \"linspace\", start = 0.1, stop = 4.0, num = 40 }\n\
             \"bay.friction\" = { dist = \"choice\", values = [0.05, 0.1] }\n",
            "test",
            None,
        )
        .unwrap();
        assert_eq!(s.runs, 80);
        let e = CampaignSpec::parse(
            "[campaign]\nname = \"g\"\nruns = 3\nseed = 1\nsampler = \"grid\"\nscenario = \"heavy-cargo.toml\"\n\
             [dispersion]\n\"extraction.traction_ratio\" = { dist = \"linspace\", start = 0.1, stop = 4.0, num = 40 }\n",
            "test",
            None,
        )
        .unwrap_err();
        assert!(e.rule.contains("exactly the product"), "{e}");
    }

    #[test]
    fn units_from_suffixes() {
        assert_eq!(unit_of("line.ea_n"), "N");
        assert_eq!(unit_of("wind.gust_max_mps"), "m/s");
        assert_eq!(unit_of("bay.friction"), "");
        assert_eq!(unit_of("extraction.traction_ratio"), "");
        assert_eq!(unit_of("bay.floor_y_m.2"), "m");
        assert_eq!(unit_of("payload.angle_of_attack_deg"), "deg");
    }

    #[test]
    fn hash_ignores_comments_and_output_options() {
        let d = "[dispersion]\n\"bay.friction\" = { dist = \"uniform\", low = 0.05, high = 0.1 }\n";
        let a = parse(d).unwrap();
        let b = parse(&format!("# a comment\n[output]\nrows_per_part = 7\n{d}")).unwrap();
        assert_eq!(a.hash, b.hash);
        let c = CampaignSpec::parse(
            &format!("{}{d}", HEAD.replace("seed = 1", "seed = 2")),
            "t",
            None,
        )
        .unwrap();
        assert_ne!(a.hash, c.hash);
    }
}
