//! What a directory already holds of a campaign's shard: the check before running (foreign
//! files, other campaigns, other engine versions, damaged parts are refused), the shard's done
//! run_ids (one bit per run) and part files, and the removal of a killed writer's temporary
//! files. Resume runs the missing run_ids; since a run's row depends only on (spec, run_id), the
//! result is the same as an uninterrupted run whatever the thread count, shard split or order.

use crate::file_metadata as keys;
use std::path::{Path, PathBuf};

use crate::campaign::listing::list_dir;
use crate::campaign::naming::{manifest_file_name, Kind, Shard};
use crate::campaign::output::{self, read_metadata, read_run_ids, ENGINE_VERSION, GIT_REVISION};
use crate::campaign::spec::CampaignSpec;
use crate::error::{Error, InputError, Result};

/// One bit per run_id of the shard.
pub(crate) struct DoneSet {
    shard: Shard,
    bits: Vec<u64>,
    pub(crate) count: u64,
}

impl DoneSet {
    pub(crate) fn new(shard: Shard, runs: u64) -> DoneSet {
        DoneSet {
            shard,
            bits: vec![0; shard.len(runs).div_ceil(64) as usize],
            count: 0,
        }
    }
    /// Mark `id`; false if it was already marked.
    fn insert(&mut self, id: u64) -> bool {
        let j = (id - (self.shard.k - 1)) / self.shard.n;
        let (w, b) = ((j / 64) as usize, j % 64);
        let fresh = self.bits[w] & (1 << b) == 0;
        self.bits[w] |= 1 << b;
        self.count += fresh as u64;
        fresh
    }
    pub(crate) fn contains_index(&self, j: u64) -> bool {
        self.bits[(j / 64) as usize] & (1 << (j % 64)) != 0
    }
}

pub(crate) fn refuse(dir: &Path, rule: String) -> Error {
    InputError::new(output_directory(dir), "", rule).into()
}

/// How a refusal names the directory.
fn output_directory(dir: &Path) -> String {
    format!("output directory {}", dir.display())
}

/// Scan the directory: refuse foreign files and other campaigns, collect this shard's done
/// run_ids and its part files. With `verify`, every part's rows are checked against its
/// checksum (the scan before running: a damaged part is refused, never counted as done).
pub(crate) fn scan(
    dir: &Path,
    spec: &CampaignSpec,
    kind: Kind,
    shard: Shard,
    warnings: &mut Vec<String>,
    verify: bool,
) -> Result<(DoneSet, Vec<(PathBuf, u64)>)> {
    let io = |e| Error::io("reading", dir, e);
    let listing = list_dir(dir).map_err(io)?;
    if let Some(f) = listing.foreign.first() {
        return Err(refuse(
            dir,
            format!(
                "holds {}, which is not a part of a campaign (readers use DIR/*.parquet): choose another --out",
                f.display()
            ),
        ));
    }
    let mut done = DoneSet::new(shard, spec.runs);
    let mut mine = Vec::new();
    for (path, pn) in &listing.parts {
        if pn.hash8 != spec.hash8() {
            // The same campaign at another run count: say why it cannot grow.
            let recorded = read_metadata(path).ok().and_then(|md| {
                let runs: u64 = md.get(keys::RUNS)?.parse().ok()?;
                (md.get(keys::SPEC_HASH)? == &spec.hash_with_runs(runs)).then_some(runs)
            });
            if let (Some(runs), Some(why)) = (recorded, spec.why_not_grow()) {
                return Err(refuse(
                    dir,
                    format!(
                        "holds this campaign with {runs} runs, not {}: {why}",
                        spec.runs
                    ),
                ));
            }
            return Err(refuse(
                dir,
                format!(
                    "holds parts of a different campaign (spec hash {}..., e.g. {}; this campaign is {}...): choose another --out",
                    pn.hash8,
                    path.display(),
                    spec.hash8()
                ),
            ));
        }
        if pn.kind != kind {
            return Err(refuse(
                dir,
                format!(
                    "holds {} files of this campaign ({}); a dry run and a real run need separate directories",
                    pn.kind.as_str(),
                    path.display()
                ),
            ));
        }
        let md = read_metadata(path).map_err(|e| Error::io("reading", path, e))?;
        if md.get(keys::SPEC_HASH).map(String::as_str) != Some(spec.hash.as_str()) {
            return Err(refuse(
                dir,
                format!(
                    "holds {} whose full spec hash is not this campaign's {}: choose another --out",
                    path.display(),
                    spec.hash
                ),
            ));
        }
        let version = md.get(keys::ENGINE_VERSION).cloned().unwrap_or_default();
        if version != ENGINE_VERSION {
            return Err(refuse(
                dir,
                format!(
                    "holds {} written by engine version {version}; this is {ENGINE_VERSION}, whose rows may differ: choose another --out",
                    path.display()
                ),
            ));
        }
        let rev = md.get(keys::GIT_REVISION).cloned().unwrap_or_default();
        if rev != GIT_REVISION {
            let w = format!(
                "warning: {} was written by git revision {rev}, this binary is {GIT_REVISION}",
                path.display()
            );
            if !warnings.contains(&w) && warnings.len() < 3 {
                warnings.push(w);
            }
        }
        let ids = if verify {
            output::read_run_ids_verified(path)
        } else {
            read_run_ids(path)
        };
        // A damaged part is refused (the directory is not resumable as it is), keeping the
        // checksum's verdict as the cause.
        let ids = ids
            .map_err(|e| Error::reading_part(path, e).refusing_damage_as(output_directory(dir)))?;
        for id in &ids {
            if *id >= spec.runs {
                return Err(refuse(
                    dir,
                    format!(
                        "holds run_id {id} ({}), beyond this campaign's {} runs: a campaign grows \
                         but does not shrink (give --runs {} or more, or choose another --out)",
                        path.display(),
                        spec.runs,
                        id + 1
                    ),
                ));
            }
            if shard.contains(*id) && !done.insert(*id) {
                return Err(Error::Check(format!(
                    "run_id {id} appears twice in {} (found again in {})",
                    dir.display(),
                    path.display()
                )));
            }
        }
        if pn.shard == shard {
            mine.push((path.clone(), ids.len() as u64));
        }
    }
    // Temporary files of this shard are leftovers of a killed writer (we hold the shard lock).
    let own = format!("{}-{}-{}-", kind.prefix(), spec.hash8(), shard.tag());
    let own_manifest = manifest_file_name(kind, spec.hash8(), shard);
    for (t, target) in &listing.tmp {
        if target.starts_with(&own) || target.starts_with(&own_manifest) {
            let _ = std::fs::remove_file(t);
        }
    }
    // Temporary traces of this shard's runs: leftovers of a killed worker (a finished trace is
    // renamed into place, so `run-<id>.parquet` is never half-written).
    for (t, id) in &listing.trace_tmp {
        if shard.contains(*id) {
            let _ = std::fs::remove_file(t);
        }
    }
    Ok((done, mine))
}
