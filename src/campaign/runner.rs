//! Running (or resuming) one shard of a campaign: lock the directory, check what it holds
//! ([`crate::campaign::resume`]), write the manifest, run the missing runs
//! ([`crate::campaign::executor`], or the rare-event level loop), then summarise the shard and
//! write the manifest again.

use std::path::PathBuf;
use std::time::Instant;

use crate::campaign::dirlock;
use crate::campaign::engine::Engine;
use crate::campaign::executor::{dir_stop_state, execute, execute_blocks};
use crate::campaign::listing::list_dir;
use crate::campaign::manifest::{manifest_path, shard_manifest, shard_stats, write_manifest};
use crate::campaign::naming::Kind;
use crate::campaign::options::Options;
use crate::campaign::output;
use crate::campaign::report::Report;
use crate::campaign::resume::{refuse, scan};
use crate::campaign::spec::CampaignSpec;
use crate::campaign::stats::CampaignStats;
use crate::campaign::stop_reader::DirReader;
use crate::error::{Error, Result};

/// Run (or resume) one shard of a campaign into `opts.out_dir`.
pub fn run_campaign(spec: &CampaignSpec, opts: &Options, engine: &dyn Engine) -> Result<Report> {
    let start = Instant::now();
    let dir = &opts.out_dir;
    let kind = if opts.dry_run {
        Kind::Inputs
    } else {
        Kind::Runs
    };
    let shard = opts.shard;
    crate::rare::campaign::check_options(spec, shard, opts.dry_run)?;
    let subset = matches!(spec.rare, Some(crate::rare::spec::RareSpec::Subset { .. }));
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::io("cannot create the output directory", dir, e))?;
    // One writer per shard, one shard count per directory (see `dirlock`): decided under the
    // directory's lock; the shard's lock file is made only once this run will write.
    let dir_guard = dirlock::lock_dir(dir)?;
    dirlock::check(dir, spec, kind, shard)?;

    let mut warnings = Vec::new();
    let (done, _) = scan(dir, spec, kind, shard, &mut warnings, true)?;
    let shard_total = shard.len(spec.runs);
    let already_done = done.count;
    let mut was_complete = false;
    // A dry run samples every input: the rule reads outputs.
    let rule = spec.stop.as_ref().filter(|_| kind == Kind::Runs);
    let mut reader = DirReader::default();
    let stopped_before = match rule {
        Some(r) if already_done > 0 => dir_stop_state(dir, spec, r, &mut reader)?.stop_at.is_some(),
        _ => false,
    };
    // A finished subset simulation replays to its outcome from the rows alone.
    let mut rare = match subset && already_done > 0 {
        true => crate::rare::campaign::execute_subset(spec, opts, engine, true)?.result,
        false => None,
    };
    if stopped_before || rare.is_some() {
        was_complete = true;
    } else if already_done > 0 && !opts.resume {
        if already_done == shard_total {
            was_complete = true;
        } else {
            return Err(refuse(
                dir,
                format!(
                    "already holds {already_done} of the {shard_total} runs of shard {shard} of this campaign: \
                     continue it with --resume, or choose another --out"
                ),
            ));
        }
    }

    // A complete shard is only summarised: nothing to lock, so a read-only directory works.
    let lock = if was_complete {
        None
    } else {
        Some(dirlock::lock_shard(dir, spec, kind, shard)?)
    };
    drop(dir_guard);

    let mpath = manifest_path(dir, spec, kind, shard);
    let cannot_write = |e| Error::io("cannot write", &mpath, e);
    let mut ran = 0;
    if !was_complete && already_done < shard_total {
        write_manifest(
            &mpath,
            spec,
            kind,
            shard,
            &shard_manifest(
                spec,
                kind,
                shard,
                done.count,
                &[],
                &CampaignStats::default(),
                None,
            ),
        )
        .map_err(cannot_write)?;
        ran = match rule {
            None if subset => {
                let r = crate::rare::campaign::execute_subset(spec, opts, engine, false)?;
                rare = r.result;
                r.ran
            }
            None => execute(spec, opts, engine, kind, &done, 0..shard_total)?,
            Some(r) => execute_blocks(spec, r, opts, engine, &mut reader, &mut warnings)?,
        };
    }

    let (done, mine) = scan(dir, spec, kind, shard, &mut warnings, false)?;
    let stop_state = match rule {
        Some(r) => Some(dir_stop_state(dir, spec, r, &mut reader)?),
        None => None,
    };
    // A stopped campaign's summary is its result, run_ids 0..n of every shard; otherwise this
    // shard's rows.
    let stats = match stop_state.as_ref().and_then(|s| s.stop_at) {
        Some(n) => {
            let mut st = CampaignStats::default();
            let listing = list_dir(dir).map_err(|e| Error::io("reading", dir, e))?;
            for p in listing.runs_of(spec.hash8()) {
                output::accumulate_stats_below(&p, &mut st, Some(n))
                    .map_err(|e| Error::io("reading", &p, e))?;
            }
            st
        }
        None => shard_stats(&mine, kind)?,
    };
    let mut m = shard_manifest(
        spec,
        kind,
        shard,
        done.count,
        &mine,
        &stats,
        stop_state.as_ref(),
    );
    if kind == Kind::Runs && !subset {
        let parts: Vec<PathBuf> = mine.iter().map(|(p, _)| p.clone()).collect();
        rare = crate::rare::campaign::importance_result(spec, &parts)?;
    }
    if subset {
        m.complete = rare.is_some();
    }
    m.rare = rare.clone();
    if !was_complete {
        write_manifest(&mpath, spec, kind, shard, &m).map_err(cannot_write)?;
    }
    drop(lock);
    Ok(Report {
        dir: dir.clone(),
        kind,
        shard,
        ran,
        already_done,
        was_complete,
        stats,
        manifest: m,
        elapsed: start.elapsed(),
        warnings,
        stop: stop_state,
        rare,
    })
}
