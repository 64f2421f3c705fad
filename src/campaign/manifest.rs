//! A shard's manifest: what the campaign is, which parts it wrote, whether it is complete, and the
//! engine's own counts, stored as a zero-row Parquet file with the parts' schema whose footer
//! holds the manifest's JSON (see [`crate::campaign::naming::MANIFEST_PREFIX`]).

use crate::file_metadata as keys;
use std::io;
use std::path::{Path, PathBuf};

use crate::campaign::checksum;
use crate::campaign::naming::{manifest_file_name, Kind, Shard};
use crate::campaign::output::{
    self, codec, columns, file_metadata, read_metadata, ENGINE_VERSION, GIT_REVISION,
};
use crate::campaign::spec::CampaignSpec;
use crate::campaign::stats::CampaignStats;
use crate::campaign::stop::StopState;
use crate::error::Error;
use crate::output::table;

/// The manifest of one shard: what the campaign is, which parts it wrote, whether it is complete,
/// and the engine's own counts (the interop check compares DuckDB and polars against them).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    pub schema_version: u32,
    pub kind: String,
    pub campaign_name: String,
    pub campaign_origin: String,
    pub spec_hash: String,
    pub engine_version: String,
    pub git_revision: String,
    pub sampler: String,
    pub runs: u64,
    pub seed: u64,
    pub shard: String,
    /// run_ids belonging to this shard.
    pub shard_runs: u64,
    /// Rows of this shard present in the directory.
    pub rows: u64,
    pub complete: bool,
    pub parts: Vec<ManifestPart>,
    pub status_counts: std::collections::BTreeMap<String, u64>,
    pub line_sail: crate::campaign::stats::Proportion,
    pub danger_strike: crate::campaign::stats::Proportion,
    /// Every event's counts, by column (`event_<name>`).
    #[serde(default)]
    pub events: std::collections::BTreeMap<String, crate::campaign::stats::Proportion>,
    pub dispersed: Vec<String>,
    /// With `[stop]`: the rule's state on the directory when the manifest was written.
    #[serde(default, skip_deserializing)]
    pub stop: Option<crate::campaign::stop::StopState>,
    /// A rare-event campaign's estimate (subset: once finished; importance: over this shard).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rare: Option<crate::rare::campaign::RareResult>,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ManifestPart {
    pub file: String,
    pub rows: u64,
}

/// The manifest of `spec`'s shard in `dir`.
pub fn manifest_path(dir: &Path, spec: &CampaignSpec, kind: Kind, shard: Shard) -> PathBuf {
    dir.join(manifest_file_name(kind, spec.hash8(), shard))
}

/// Write the manifest atomically (temporary file, then rename) as a zero-row part.
pub fn write_manifest(
    path: &Path,
    spec: &CampaignSpec,
    kind: Kind,
    shard: Shard,
    m: &Manifest,
) -> io::Result<()> {
    let pitch = kind == Kind::Runs && spec.pitch_history_points.is_some();
    let mut cols = columns(&spec.dims, &spec.events, &[], kind, pitch);
    if let Some(rare) = &spec.rare {
        let method = match rare {
            crate::rare::spec::RareSpec::Subset { .. } => crate::rare::columns::Method::Subset,
            crate::rare::spec::RareSpec::Importance { .. } => {
                crate::rare::columns::Method::Importance
            }
        };
        crate::rare::columns::append_empty(&spec.dims, method, &mut cols);
    }
    let mut md = file_metadata(spec, kind, shard);
    let batch = table::record_batch(&cols, table::schema(&cols, &md))?;
    md.push((keys::ROWS_SHA256.into(), checksum::of_batch(&batch)?));
    md.push((
        keys::MANIFEST.into(),
        serde_json::to_string_pretty(m).map_err(io::Error::other)?,
    ));
    table::write_batch(path, &batch, &md, codec(spec))
}

/// The JSON of a manifest file.
pub fn read_manifest(path: &Path) -> io::Result<serde_json::Value> {
    let md = read_metadata(path)?;
    let text = md
        .get(keys::MANIFEST)
        .ok_or_else(|| io::Error::other(format!("{} has no {}", path.display(), keys::MANIFEST)))?;
    serde_json::from_str(text).map_err(io::Error::other)
}

/// The manifest of a shard that holds `rows` rows in `parts`.
pub(crate) fn shard_manifest(
    spec: &CampaignSpec,
    kind: Kind,
    shard: Shard,
    rows: u64,
    parts: &[(PathBuf, u64)],
    stats: &CampaignStats,
    stop: Option<&StopState>,
) -> Manifest {
    let shard_runs = shard.len(spec.runs);
    Manifest {
        schema_version: crate::campaign::spec::SCHEMA_VERSION,
        kind: kind.as_str().to_string(),
        campaign_name: spec.name.clone(),
        campaign_origin: spec.origin.clone(),
        spec_hash: spec.hash.clone(),
        engine_version: ENGINE_VERSION.to_string(),
        git_revision: GIT_REVISION.to_string(),
        sampler: spec.sampler.as_str().to_string(),
        runs: spec.runs,
        seed: spec.seed,
        shard: shard.to_string(),
        shard_runs,
        rows,
        complete: rows == shard_runs || stop.is_some_and(|s| s.stop_at.is_some()),
        parts: parts
            .iter()
            .map(|(p, n)| ManifestPart {
                file: p.file_name().unwrap().to_string_lossy().to_string(),
                rows: *n,
            })
            .collect(),
        status_counts: stats.status_counts.clone(),
        line_sail: stats.line_sail,
        danger_strike: stats.danger_strike,
        events: stats.events.iter().cloned().collect(),
        dispersed: spec.dims.iter().map(|d| d.path.clone()).collect(),
        stop: stop.cloned(),
        rare: None,
    }
}

/// Statistics over this shard's parts.
pub(crate) fn shard_stats(parts: &[(PathBuf, u64)], kind: Kind) -> Result<CampaignStats, Error> {
    let mut stats = CampaignStats::default();
    for (p, _) in parts {
        match kind {
            Kind::Runs => {
                output::accumulate_stats(p, &mut stats).map_err(|e| Error::io("reading", p, e))?;
            }
            Kind::Inputs => {
                let (names, rows) =
                    output::read_cells(p).map_err(|e| Error::io("reading", p, e))?;
                let err = names.iter().position(|n| n == "error").unwrap_or(0);
                for r in rows {
                    stats.rows += 1;
                    let k = if r[err] == output::Cell::Null {
                        "accepted"
                    } else {
                        "refused"
                    };
                    *stats.status_counts.entry(k.to_string()).or_insert(0) += 1;
                }
            }
        }
    }
    Ok(stats)
}
