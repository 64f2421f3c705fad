//! Evaluating a shard's missing runs: rayon workers evaluate runs (each from its own seed, with a
//! thread-local workspace), a writer thread receives finished rows over a bounded channel and
//! writes a part every `rows_per_part` rows or `part_max_age_s`. Memory: the channel, one part's
//! rows and a bitset of this shard's done run_ids (one bit per run); no trajectory is kept. With
//! `[stop]`, the runs go in blocks, the rule checked on the directory before each.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, RecvTimeoutError};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::campaign::engine::{evaluate_row_keeping, Engine};
use crate::campaign::listing::list_dir;
use crate::campaign::naming::{traces_dir, Kind};
use crate::campaign::options::Options;
use crate::campaign::output::{self, Row};
use crate::campaign::resume::{scan, DoneSet};
use crate::campaign::spec::CampaignSpec;
use crate::campaign::stop::{self, StopRule, StopState};
use crate::campaign::stop_reader::DirReader;
use crate::error::{Error, Result};

/// The stop rule on the directory's complete prefix (every shard's result parts of this spec).
pub fn dir_stop_state(
    dir: &Path,
    spec: &CampaignSpec,
    rule: &StopRule,
    reader: &mut DirReader,
) -> Result<StopState> {
    let listing = list_dir(dir).map_err(|e| Error::io("reading", dir, e))?;
    let files = listing.runs_of(spec.hash8());
    let data = reader
        .read(rule, &files)
        .map_err(|e| Error::io("reading", dir, e))?;
    Ok(stop::state(rule, &data))
}

/// Work through the shard's run_ids in blocks of `check_every`, evaluating the stop rule on the
/// directory's complete prefix before each block; stop when it has a stop point (or at
/// max_runs). Each block's rows are written before the next check, so the prefix grows.
pub(crate) fn execute_blocks(
    spec: &CampaignSpec,
    rule: &StopRule,
    opts: &Options,
    engine: &dyn Engine,
    reader: &mut DirReader,
    warnings: &mut Vec<String>,
) -> Result<u64> {
    let shard = opts.shard;
    // The shard's index j of the first run_id >= id.
    let j_at = |id: u64| (id + shard.n - 1).saturating_sub(shard.k - 1) / shard.n;
    let mut ran = 0;
    let mut start = 0;
    while start < spec.runs {
        if dir_stop_state(&opts.out_dir, spec, rule, reader)?
            .stop_at
            .is_some()
        {
            break;
        }
        let end = (start + rule.check_every).min(spec.runs);
        let (done, _) = scan(&opts.out_dir, spec, Kind::Runs, shard, warnings, false)?;
        let range = j_at(start)..j_at(end).min(shard.len(spec.runs));
        ran += execute(spec, opts, engine, Kind::Runs, &done, range)?;
        start = end;
    }
    Ok(ran)
}

/// Evaluate the missing runs of the shard whose index j (run_id = shard.run_id(j)) lies in
/// `range`, and stream their rows into parts (the last one written when the range is done).
pub(crate) fn execute(
    spec: &CampaignSpec,
    opts: &Options,
    engine: &dyn Engine,
    kind: Kind,
    done: &DoneSet,
    range: std::ops::Range<u64>,
) -> Result<u64> {
    let shard = opts.shard;
    let shard_total = shard.len(spec.runs);
    let sampler = spec.sampler();
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("airdrop-run-{i}"))
        .build()
        .map_err(|source| Error::Threads { threads, source })?;

    let pb = if opts.progress {
        let pb = ProgressBar::with_draw_target(Some(shard_total), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} runs, {rate}, ETA {eta}, {msg}",
            )
            .expect("a valid template")
            .with_key(
                "rate",
                |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.1} runs/s", s.per_sec());
                },
            )
            .progress_chars("=> "),
        );
        pb
    } else {
        ProgressBar::hidden()
    };
    pb.set_position(done.count);
    pb.reset_eta();
    pb.set_message("failed 0");

    let abort = AtomicBool::new(false);
    let failed = AtomicU64::new(0);
    let ran = AtomicU64::new(0);
    let write_error: Mutex<Option<Error>> = Mutex::new(None);
    let rows_per_part = spec.output.rows_per_part as usize;
    // Bounded: workers block rather than pile rows up when the disk is slow.
    let (tx, rx) = sync_channel::<Row>(4 * threads + rows_per_part.min(1024));
    let dir = &opts.out_dir;
    let trace_dir = match (kind, spec.output.trace_every_steps) {
        (Kind::Runs, Some(_)) => {
            let t = traces_dir(dir);
            std::fs::create_dir_all(&t).map_err(|e| Error::io("cannot create", &t, e))?;
            Some(dir.as_path())
        }
        _ => None,
    };

    std::thread::scope(|scope| {
        let writer = scope.spawn(|| {
            let mut buf: Vec<Row> = Vec::with_capacity(rows_per_part.min(1024));
            let mut parts = 0u64;
            let mut failed_once = false;
            let flush = |buf: &mut Vec<Row>, parts: &mut u64| -> Result<()> {
                if buf.is_empty() {
                    return Ok(());
                }
                let res = match opts.injected_write_fault(*parts) {
                    Some(e) => Err(e),
                    None => output::write_part(dir, spec, kind, shard, buf),
                };
                let first = buf.iter().map(|r| r.run_id).min().unwrap_or(0);
                buf.clear();
                match res {
                    Ok(_) => {
                        *parts += 1;
                        Ok(())
                    }
                    Err(e) => Err(Error::Write {
                        what: format!(
                            "writing the part starting at run_id {first} in {}{} failed (the {} \
                             parts written so far stay readable; fix the cause and continue with \
                             --resume)",
                            dir.display(),
                            output::write_probe_note(&e, dir),
                            parts
                        ),
                        source: e,
                    }),
                }
            };
            // A part closes at rows_per_part rows or when its first row is part_max_age old,
            // whichever comes first (the rows, sorted by run_id in the table, do not depend on
            // where parts close).
            let rx = rx; // owned by this thread
            let max_age = spec.output.part_max_age;
            let mut opened: Option<Instant> = None;
            loop {
                let next = match opened {
                    None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
                    Some(t) => rx.recv_timeout(max_age.saturating_sub(t.elapsed())),
                };
                match next {
                    Ok(_) if failed_once => continue, // drain: no worker blocks on a full channel
                    Ok(row) => {
                        opened.get_or_insert_with(Instant::now);
                        buf.push(row);
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => break,
                }
                let due =
                    buf.len() >= rows_per_part || opened.is_some_and(|t| t.elapsed() >= max_age);
                if due && !failed_once {
                    opened = None;
                    if let Err(e) = flush(&mut buf, &mut parts) {
                        *write_error.lock().unwrap() = Some(e);
                        abort.store(true, Ordering::SeqCst);
                        failed_once = true;
                    }
                }
            }
            if !failed_once {
                if let Err(e) = flush(&mut buf, &mut parts) {
                    *write_error.lock().unwrap() = Some(e);
                }
            }
        });

        pool.install(|| {
            // One run per rayon job: a run is milliseconds, far above a job's cost, and rayon
            // cannot split a leaf once a worker has started it. With its default adaptive
            // splitting the last leaves held tens of runs, and one core idled at the end of
            // every campaign (up to 1.25 s in 2,000 runs) while the other finished its leaf.
            // (A usize range: rayon does not index ranges of u64, and `with_max_len` needs an
            // indexed iterator.)
            let to_usize = |x: u64| usize::try_from(x).expect("a shard's run count fits in usize");
            (to_usize(range.start)..to_usize(range.end))
                .into_par_iter()
                .with_max_len(1)
                .map(|j| j as u64)
                .filter(|j| !done.contains_index(*j))
                .for_each_with(tx, |tx, j| {
                    if abort.load(Ordering::Relaxed)
                        || opts
                            .cancel
                            .as_ref()
                            .is_some_and(|c| c.load(Ordering::Relaxed))
                    {
                        return;
                    }
                    let id = shard.run_id(j);
                    let row =
                        match evaluate_row_keeping(spec, &sampler, engine, id, kind, trace_dir) {
                            Ok(row) => row,
                            Err(e) => {
                                let mut w = write_error.lock().unwrap();
                                if w.is_none() {
                                    *w = Some(e);
                                }
                                abort.store(true, Ordering::SeqCst);
                                return;
                            }
                        };
                    opts.after_run();
                    let bad = match kind {
                        Kind::Runs => row.summary.status.is_failure(),
                        Kind::Inputs => row.summary.error.is_some(),
                    };
                    if tx.send(row).is_err() {
                        abort.store(true, Ordering::SeqCst);
                        return;
                    }
                    ran.fetch_add(1, Ordering::Relaxed);
                    let f = failed.load(Ordering::Relaxed) + bad as u64;
                    if bad {
                        failed.fetch_add(1, Ordering::Relaxed);
                    }
                    pb.inc(1);
                    if bad {
                        pb.set_message(format!("failed {f}"));
                    }
                });
        });
        // The sender moved into the rayon job is dropped with it; the writer then finishes.
        writer.join().expect("the writer thread does not panic");
    });
    pb.finish_and_clear();
    if let Some(e) = write_error.into_inner().unwrap() {
        return Err(e);
    }
    Ok(ran.load(Ordering::Relaxed))
}
