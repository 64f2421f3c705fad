//! A campaign's results gathered from any set of part files: one directory written by one
//! process, by many shards, or assembled from several machines, or one merged file. Used by
//! `airdrop status` (completeness: every run_id exactly once) and `airdrop merge` (one file
//! sorted by run_id, metadata kept).

use crate::file_metadata as keys;
use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{Array, Int64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::Schema;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use sha2::{Digest, Sha256};

use crate::campaign::checksum::{self, RowsHasher};
use crate::campaign::listing::list_dir;
use crate::campaign::naming::Kind;
use crate::campaign::output::{self, read_metadata, Cell};
use crate::campaign::spec::Overrides;
use crate::campaign::stats::{CampaignStats, ExactValues};
use crate::campaign::stop::{self, StopState};
use crate::campaign::stop_reader::DirReader;
use crate::error::{Error, Result};
use crate::outcome::RunStatus;
use crate::output::table::writer_properties_compressed;

/// The part files of one campaign, checked to belong together.
#[derive(Clone, Debug)]
pub struct Parts {
    pub files: Vec<PathBuf>,
    /// Key-value metadata of the first file (the campaign spec, its hash, versions).
    pub metadata: HashMap<String, String>,
    pub spec_hash: String,
    pub campaign_name: String,
    /// Number of runs the campaign spec asks for.
    pub runs: u64,
}

/// Find the result parts of `input` (a campaign directory or one `.parquet` file) and check that
/// they are all results of one campaign (one spec hash).
pub fn find_parts(input: &Path) -> Result<Parts> {
    let files: Vec<PathBuf> = if input.is_dir() {
        let listing = list_dir(input).map_err(|e| Error::io("reading", input, e))?;
        if let Some(f) = listing.foreign.first() {
            return Err(Error::BadCampaign(format!(
                "{}: {} is not a part file of a campaign (expected part-<hash>-s<K>of<N>-<id>.parquet)",
                input.display(),
                f.display()
            )));
        }
        listing.parts_of_kind(Kind::Runs)
    } else if input.is_file() {
        vec![input.to_path_buf()]
    } else {
        return Err(Error::BadCampaign(format!(
            "{}: no such directory or file",
            input.display()
        )));
    };
    if files.is_empty() {
        return Err(Error::BadCampaign(format!(
            "{}: holds no result parts (part-*.parquet) of a campaign",
            input.display()
        )));
    }
    let metadata = read_metadata(&files[0]).map_err(|e| Error::io("reading", &files[0], e))?;
    let get = |md: &HashMap<String, String>, k: &str, f: &Path| {
        md.get(k).cloned().ok_or_else(|| {
            Error::BadCampaign(format!(
                "{}: no `{k}` metadata: not written by airdrop run",
                f.display()
            ))
        })
    };
    let spec_hash = get(&metadata, keys::SPEC_HASH, &files[0])?;
    let campaign_name = get(&metadata, keys::CAMPAIGN_NAME, &files[0])?;
    let runs: u64 = get(&metadata, keys::RUNS, &files[0])?
        .parse()
        .map_err(|_| Error::BadCampaign(format!("{}: bad airdrop.runs", files[0].display())))?;
    if get(&metadata, keys::KIND, &files[0])? != Kind::Runs.as_str() {
        return Err(Error::BadCampaign(format!(
            "{}: holds sampled inputs of a dry run, not results",
            files[0].display()
        )));
    }
    // A grown campaign's later parts record the larger run count: the campaign has the largest.
    let mut runs = runs;
    for f in &files[1..] {
        let md = read_metadata(f).map_err(|e| Error::io("reading", f, e))?;
        if let Some(r) = md.get(keys::RUNS).and_then(|r| r.parse::<u64>().ok()) {
            runs = runs.max(r);
        }
        let h = get(&md, keys::SPEC_HASH, f)?;
        if h != spec_hash {
            return Err(Error::BadCampaign(format!(
                "{}: parts of different campaigns: {} has spec hash {} but {} has {}",
                input.display(),
                files[0].display(),
                &spec_hash[..8.min(spec_hash.len())],
                f.display(),
                &h[..8.min(h.len())]
            )));
        }
    }
    Ok(Parts {
        files,
        metadata,
        spec_hash,
        campaign_name,
        runs,
    })
}

/// Completeness of a campaign's results.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Completeness {
    pub campaign_name: String,
    pub spec_hash: String,
    pub parts: usize,
    /// Runs the spec asks for.
    pub runs: u64,
    /// Rows found (duplicates counted).
    pub rows: u64,
    /// Every run_id in 0..runs present exactly once, and nothing else.
    pub complete: bool,
    /// Number of run_ids in 0..runs not found.
    pub missing_count: u64,
    /// The first [`MAX_LISTED_MISSING`] of them, ascending.
    pub missing_run_ids: Vec<u64>,
    /// All of them as inclusive ranges [first, last], ascending (at most one more range than
    /// rows found, so their size follows what is on disk).
    pub missing_ranges: Vec<[u64; 2]>,
    /// run_ids present more than once.
    pub duplicate_run_ids: Vec<u64>,
    /// run_ids outside 0..runs.
    pub unexpected_run_ids: Vec<u64>,
    /// Runs the engine could not carry out (status `failed` or `diverged`, see
    /// [`RunStatus::is_failure`]): (run_id, status, error). `no_exit` runs are outcomes, not here.
    pub failed: Vec<FailedRun>,
    /// With `[stop]`: the rule's state. Once it has a stop point n, the result is run_ids
    /// 0..n (`runs` is n) and rows past it are counted in `outside_result_rows`, not above.
    pub stop: Option<StopState>,
    pub outside_result_rows: u64,
    /// SHA-256 over every cell of the table sorted by run_id (columns by name), bit-exact:
    /// two results with the same hash hold the same rows.
    pub content_sha256: String,
}

/// The most missing run_ids listed one by one (all of them are in the ranges).
pub const MAX_LISTED_MISSING: usize = 100_000;

/// The run_ids of 0..runs absent from a sorted, deduplicated list.
struct MissingRuns {
    count: u64,
    listed: Vec<u64>,
    ranges: Vec<[u64; 2]>,
}

impl MissingRuns {
    fn between(present: &[u64], runs: u64) -> MissingRuns {
        let mut m = MissingRuns {
            count: 0,
            listed: Vec::new(),
            ranges: Vec::new(),
        };
        let mut next = 0u64;
        let gap = |lo: u64, hi_excl: u64, m: &mut MissingRuns| {
            if lo >= hi_excl {
                return;
            }
            m.count += hi_excl - lo;
            m.ranges.push([lo, hi_excl - 1]);
            let room = MAX_LISTED_MISSING - m.listed.len();
            let take = (hi_excl - lo).min(room as u64);
            m.listed.extend(lo..lo + take);
        };
        for &id in present {
            gap(next, id, &mut m);
            next = id + 1;
        }
        gap(next, runs, &mut m);
        m
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct FailedRun {
    pub run_id: u64,
    pub status: RunStatus,
    pub error: Option<String>,
}

/// Read every part of `parts`: completeness, failed runs, statistics and the content hash.
/// Memory follows the rows on disk, not the number of runs the metadata claims.
pub fn completeness(parts: &Parts) -> Result<(Completeness, CampaignStats)> {
    completeness_exact(parts).map(|(c, s, _)| (c, s))
}

/// [`completeness`], also keeping every value of the double summary fields (exact percentiles).
pub fn completeness_exact(parts: &Parts) -> Result<(Completeness, CampaignStats, ExactValues)> {
    let stop = stop_state(parts)?;
    let limit = stop.as_ref().and_then(|s| s.stop_at);
    // A finished subset simulation's result is the runs of its levels, not max_levels'.
    let subset_runs = match parts.metadata.get(keys::CAMPAIGN_SPEC) {
        Some(text) => crate::rare::campaign::finished_subset_runs(text, &parts.files)?,
        None => None,
    };
    let runs = limit.or(subset_runs).unwrap_or(parts.runs);
    let mut outside = 0u64;
    let mut exact = ExactValues::new();
    // The run_ids found, one entry per row on disk (never one per run of the spec: its
    // `airdrop.runs` is a number in a file, and may be 2^32 - 1 or crafted).
    let mut ids: Vec<u64> = Vec::new();
    let mut unexpected = Vec::new();
    let mut rows = 0u64;
    let mut failed = Vec::new();
    let mut stats = CampaignStats::default();
    // (run_id, cells) of every row, for the content hash.
    let mut table: Vec<(u64, Vec<(String, Cell)>)> = Vec::new();
    for f in &parts.files {
        output::accumulate_stats_below(f, &mut stats, limit)
            .map_err(|e| Error::io("reading", f, e))?;
        let (names, cells) = output::read_cells(f).map_err(|e| Error::reading_part(f, e))?;
        let col = |n: &str| names.iter().position(|x| x == n);
        let (Some(id_col), Some(status_col)) = (col("run_id"), col("status")) else {
            return Err(Error::BadCampaign(format!(
                "{}: no run_id or status column",
                f.display()
            )));
        };
        let error_col = col("error");
        let slots: Vec<(usize, usize)> = names
            .iter()
            .enumerate()
            .filter_map(|(i, n)| exact.slot(n).map(|s| (i, s)))
            .collect();
        for row in cells {
            if let (Some(n), Cell::I64(id)) = (limit, &row[id_col]) {
                if *id as u64 >= n {
                    outside += 1;
                    continue;
                }
            }
            for &(i, slot) in &slots {
                if let Some(x) = row[i].f64() {
                    exact.add(slot, x);
                }
            }
            rows += 1;
            let id = match &row[id_col] {
                Cell::U64(v) => *v,
                Cell::I64(v) if *v >= 0 => *v as u64,
                other => {
                    return Err(Error::BadCampaign(format!(
                        "{}: run_id {other:?} is not a run id",
                        f.display()
                    )))
                }
            };
            if id < runs {
                ids.push(id);
            } else {
                unexpected.push(id);
            }
            let status = RunStatus::parse_cell(match &row[status_col] {
                Cell::Str(s) => Some(s),
                _ => None,
            })
            .map_err(|e| Error::BadCampaign(format!("{}: run {id}: {e}", f.display())))?;
            if status.is_failure() {
                let error = error_col.and_then(|c| match &row[c] {
                    Cell::Str(s) => Some(s.clone()),
                    _ => None,
                });
                failed.push(FailedRun {
                    run_id: id,
                    status,
                    error,
                });
            }
            let mut named: Vec<(String, Cell)> = names.iter().cloned().zip(row).collect();
            named.sort_by(|a, b| a.0.cmp(&b.0));
            table.push((id, named));
        }
    }
    table.sort_by_key(|(id, _)| *id);
    let mut h = Sha256::new();
    for (_, row) in &table {
        for (name, cell) in row {
            h.update(name.as_bytes());
            h.update(b"=");
            h.update(format!("{cell:?}").as_bytes());
            h.update(b";");
        }
        h.update(b"\n");
    }
    failed.sort_by_key(|f| f.run_id);
    unexpected.sort_unstable();
    ids.sort_unstable();
    let mut duplicate: Vec<u64> = Vec::new();
    for w in ids.windows(2) {
        if w[0] == w[1] && duplicate.last() != Some(&w[0]) {
            duplicate.push(w[0]);
        }
    }
    ids.dedup();
    let missing = MissingRuns::between(&ids, runs);
    let c = Completeness {
        campaign_name: parts.campaign_name.clone(),
        spec_hash: parts.spec_hash.clone(),
        parts: parts.files.len(),
        runs,
        rows,
        complete: missing.count == 0 && duplicate.is_empty() && unexpected.is_empty(),
        missing_count: missing.count,
        missing_run_ids: missing.listed,
        missing_ranges: missing.ranges,
        duplicate_run_ids: duplicate,
        unexpected_run_ids: unexpected,
        failed,
        content_sha256: crate::campaign::checksum::hex(&h.finalize()),
        stop,
        outside_result_rows: outside,
    };
    Ok((c, stats, exact))
}

/// The `[stop]` rule of the campaign (from the recorded spec and overrides) on these parts.
pub fn stop_state(parts: &Parts) -> Result<Option<StopState>> {
    let Some(text) = parts.metadata.get(keys::CAMPAIGN_SPEC) else {
        return Ok(None);
    };
    let runs_override = parts
        .metadata
        .get(keys::OVERRIDES)
        .and_then(|o| serde_json::from_str::<Overrides>(o).ok())
        .and_then(|o| o.runs);
    let rule = stop::from_campaign_toml(text, keys::CAMPAIGN_SPEC, runs_override)
        .map_err(|e| Error::BadCampaign(format!("the recorded campaign spec: {e}")))?;
    let Some(rule) = rule else {
        return Ok(None);
    };
    let data = DirReader::default()
        .read(&rule, &parts.files)
        .map_err(|e| {
            let dir = parts.files[0].parent().unwrap_or(Path::new("."));
            Error::reading_part(dir, e)
        })?;
    Ok(Some(stop::state(&rule, &data)))
}

/// Write every row of `parts` into one Parquet file at `out`, sorted by run_id, with the first
/// part's schema (field units) and key-value metadata (`airdrop.shard` becomes `merged`).
/// Rows that appear more than once must be identical; one copy is kept.
pub fn merge(parts: &Parts, out: &Path) -> Result<u64> {
    let mut schema: Option<Arc<Schema>> = None;
    let mut batches: Vec<RecordBatch> = Vec::new();
    for f in &parts.files {
        let b = ParquetRecordBatchReaderBuilder::try_new(
            File::open(f).map_err(|e| Error::io("reading", f, e))?,
        )
        .map_err(|e| Error::parquet("reading", f, e))?;
        let s = b.schema().clone();
        match &schema {
            None => schema = Some(s.clone()),
            Some(first) => {
                if first.fields() != s.fields() {
                    return Err(Error::BadCampaign(format!(
                        "{}: its columns differ from {}",
                        f.display(),
                        parts.files[0].display()
                    )));
                }
            }
        }
        let footer = read_metadata(f).map_err(|e| Error::io("reading", f, e))?;
        let mut hasher = RowsHasher::new(&s);
        for batch in b.build().map_err(|e| Error::parquet("reading", f, e))? {
            let batch = batch.map_err(|e| Error::arrow(format!("reading {}", f.display()), e))?;
            hasher
                .update(&batch)
                .map_err(|e| Error::io("checksumming", f, e))?;
            batches.push(batch);
        }
        checksum::check(f, &footer, hasher.finish()).map_err(|e| Error::reading_part(f, e))?;
    }
    let schema = schema.expect("find_parts returns at least one file");
    let all = arrow_select::concat::concat_batches(&schema, &batches)
        .map_err(|e| Error::arrow("joining the parts", e))?;
    let id_col = all
        .column_by_name("run_id")
        .ok_or_else(|| Error::BadCampaign("no run_id column".into()))?;
    let ids: Vec<u64> = if let Some(a) = id_col.as_any().downcast_ref::<UInt64Array>() {
        a.values().to_vec()
    } else if let Some(a) = id_col.as_any().downcast_ref::<Int64Array>() {
        a.values().iter().map(|&v| v as u64).collect()
    } else {
        return Err(Error::BadCampaign("run_id is not an integer column".into()));
    };
    // A stopped campaign's result is run_ids 0..n.
    let limit = stop_state(parts)?
        .and_then(|s| s.stop_at)
        .unwrap_or(u64::MAX);
    let mut order: Vec<u32> = (0..all.num_rows() as u32)
        .filter(|&i| ids[i as usize] < limit)
        .collect();
    order.sort_by_key(|&i| ids[i as usize]);
    // Duplicates: keep one copy, refuse if the copies differ.
    let mut keep: Vec<u32> = Vec::with_capacity(order.len());
    for &i in &order {
        if let Some(&last) = keep.last() {
            if ids[last as usize] == ids[i as usize] {
                let a = all.slice(last as usize, 1);
                let b = all.slice(i as usize, 1);
                if a != b {
                    return Err(Error::BadCampaign(format!(
                        "run_id {} appears twice with different rows",
                        ids[i as usize]
                    )));
                }
                continue;
            }
        }
        keep.push(i);
    }
    let indices = arrow_array::UInt32Array::from(keep);
    let sorted = arrow_select::take::take_record_batch(&all, &indices)
        .map_err(|e| Error::arrow("sorting the rows by run_id", e))?;
    let mut md: Vec<(String, String)> = parts
        .metadata
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .filter(|(k, _)| k != "ARROW:schema")
        .collect();
    md.sort();
    for (k, v) in md.iter_mut() {
        if k == keys::SHARD {
            *v = "merged".into();
        }
    }
    md.push((keys::MERGED_PARTS.into(), parts.files.len().to_string()));
    md.retain(|(k, _)| k != keys::ROWS_SHA256);
    md.push((
        keys::ROWS_SHA256.into(),
        checksum::of_batch(&sorted).map_err(|e| Error::io("checksumming the rows for", out, e))?,
    ));
    // Atomically: a merged file inside a directory that a reader opens whole is never seen
    // half-written, nor is its temporary.
    crate::output::atomic::write_file(out, |file| {
        let mut w = ArrowWriter::try_new(
            file,
            schema.clone(),
            Some(writer_properties_compressed(
                &md,
                parquet::basic::Compression::ZSTD(Default::default()),
            )),
        )
        .map_err(std::io::Error::other)?;
        w.write(&sorted).map_err(std::io::Error::other)?;
        w.into_inner().map_err(std::io::Error::other)
    })
    .map_err(|e| Error::io("writing", out, e))?;
    Ok(sorted.num_rows() as u64)
}

/// The status column of a merged file, for tests.
pub fn statuses(path: &Path) -> Result<Vec<RunStatus>> {
    let b = ParquetRecordBatchReaderBuilder::try_new(
        File::open(path).map_err(|e| Error::io("reading", path, e))?,
    )
    .map_err(|e| Error::parquet("reading", path, e))?;
    let mut out = Vec::new();
    for batch in b.build().map_err(|e| Error::parquet("reading", path, e))? {
        let batch = batch.map_err(|e| Error::arrow(format!("reading {}", path.display()), e))?;
        if let Some(a) = batch
            .column_by_name("status")
            .and_then(|c| c.as_any().downcast_ref::<StringArray>().cloned())
        {
            for i in 0..a.len() {
                let cell = (!a.is_null(i)).then(|| a.value(i));
                out.push(
                    RunStatus::parse_cell(cell)
                        .map_err(|e| Error::BadCampaign(format!("{}: {e}", path.display())))?,
                );
            }
        }
    }
    Ok(out)
}
