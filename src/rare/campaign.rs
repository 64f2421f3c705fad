//! The rare-event campaigns. `sampler = "subset"`: the level loop of [`crate::rare::subset`]
//! with the engine as its limit state, a row per run; `sampler = "importance"`: the ordinary
//! runner with the proposal's draws, then the weighted estimate from the rows.
//!
//! Resume of a subset simulation: the rows on disk hold each run's `limit_g` and standard normal
//! point; the driver is run again from the start with those runs *replayed* (their `g` read,
//! not evaluated; the recomputed point must equal the recorded one bit for bit), so it reaches
//! the level and chain position where the rows end and continues there, with the rows an
//! uninterrupted run would have written. A finished simulation replays to its outcome without
//! a run. Levels are sequential (a level's seeds are the previous level's smallest `g`), so a
//! subset campaign runs as one shard; its chains run in parallel on the threads.

use std::collections::HashMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use crate::campaign::engine::{evaluate_inputs_keeping, Engine};
use crate::campaign::listing::list_dir;
use crate::campaign::naming::{traces_dir, Kind, Shard};
use crate::campaign::options::Options;
use crate::campaign::output::{self, Cell, Row};
use crate::campaign::spec::CampaignSpec;
use crate::error::{Error, Result};
use crate::rare::columns::{Method, RareCells, STD_NORMAL_PREFIX};
use crate::rare::importance::{IsAccumulator, IsEstimate};
use crate::rare::normal_space::{map_point, to_physical};
use crate::rare::spec::RareSpec;
use crate::rare::subset::{self, Outcome, Place};

/// A rare-event campaign's result, in the report and the manifest.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum RareResult {
    Subset {
        limit: String,
        outcome: Outcome,
        /// The design point's physical inputs (path, value).
        design_point_inputs: Vec<(String, f64)>,
    },
    Importance {
        limit: String,
        estimate: IsEstimate,
    },
}

impl RareResult {
    pub fn render(&self) -> String {
        let iv =
            |x: Option<(f64, f64)>| x.map_or("n/a".into(), |(a, b)| format!("[{a:.4e}, {b:.4e}]"));
        match self {
            RareResult::Subset {
                limit,
                outcome: o,
                design_point_inputs,
            } => {
                let mut s = format!(
                    "subset simulation of P({limit}): {:.4e}, CoV {}, 95% interval {}{}\n",
                    o.estimate.probability,
                    o.estimate.cov.map_or("n/a".into(), |c| format!("{c:.3}")),
                    iv(o.estimate.interval),
                    if o.converged {
                        String::new()
                    } else {
                        " (max_levels reached before the failure domain: not converged)".into()
                    }
                );
                s.push_str(&format!(
                    "  {} runs in {} levels; {} failed runs (rejected proposals); chain acceptance {}/{}\n",
                    o.runs,
                    o.levels.len(),
                    o.failed_runs,
                    o.accepted_steps,
                    o.chain_steps
                ));
                for l in &o.levels {
                    s.push_str(&format!(
                        "  level {}: threshold g <= {:.6e}, {} of {} in it (p = {:.4}), gamma {:.2}, CoV {:.3}\n",
                        l.level, l.threshold, l.in_domain, l.samples, l.probability, l.gamma, l.cov
                    ));
                }
                if !design_point_inputs.is_empty() {
                    let dp: Vec<String> = design_point_inputs
                        .iter()
                        .map(|(p, v)| format!("{p} = {v:.6}"))
                        .collect();
                    s.push_str(&format!("  design point (failing run nearest the origin): {}\n", dp.join(", ")));
                }
                if let Some(u) = &o.design_point {
                    // The [importance] shift that centres a proposal on it.
                    let shift: Vec<String> = design_point_inputs
                        .iter()
                        .zip(u)
                        .map(|((p, _), x)| format!("\"{p}\" = {x:.4}"))
                        .collect();
                    s.push_str(&format!("  in standard normal space: shift = {{ {} }}\n", shift.join(", ")));
                }
                s
            }
            RareResult::Importance { limit, estimate: e } => format!(
                "importance sampling of P({limit}): {:.4e} +- {:.3e} (standard error), 95% interval {}\n  {} runs, {} in the failure domain, {} failed runs; effective sample size {:.1}\n",
                e.probability,
                e.std_error,
                iv(Some(e.interval)),
                e.runs,
                e.failures,
                e.failed_runs,
                e.ess
            ),
        }
    }
}

/// The parts of this campaign's runs in `dir`.
fn own_parts(dir: &Path, spec: &CampaignSpec) -> Result<Vec<std::path::PathBuf>> {
    let listing = list_dir(dir).map_err(|e| Error::io("reading", dir, e))?;
    Ok(listing.runs_of(spec.hash8()))
}

/// Read `columns` of every row of `parts` (Err names a missing column).
fn read_columns(
    parts: &[std::path::PathBuf],
    columns: &[String],
    mut each: impl FnMut(&[&Cell]) -> Result<()>,
) -> Result<()> {
    for p in parts {
        let (names, rows) = output::read_cells(p).map_err(|e| Error::reading_part(p, e))?;
        let idx: Vec<usize> = columns
            .iter()
            .map(|c| {
                names
                    .iter()
                    .position(|n| n == c)
                    .ok_or_else(|| Error::Check(format!("{}: no column {c}", p.display())))
            })
            .collect::<Result<_, _>>()?;
        for r in &rows {
            let cells: Vec<&Cell> = idx.iter().map(|&i| &r[i]).collect();
            each(&cells)?;
        }
    }
    Ok(())
}

/// The importance-sampling estimate over the rows of `parts`.
pub fn importance_result(
    spec: &CampaignSpec,
    parts: &[std::path::PathBuf],
) -> Result<Option<RareResult>> {
    let Some(RareSpec::Importance { limit, .. }) = &spec.rare else {
        return Ok(None);
    };
    let mut acc = IsAccumulator::default();
    let cols = [
        "importance_weight".to_string(),
        "in_failure_domain".to_string(),
    ];
    read_columns(parts, &cols, |c| {
        let w = c[0].f64().unwrap_or(0.0);
        let fail = match c[1] {
            Cell::Bool(b) => Some(*b),
            _ => None,
        };
        acc.add(w, fail);
        Ok(())
    })?;
    Ok(Some(RareResult::Importance {
        limit: limit.text.clone(),
        estimate: acc.estimate(),
    }))
}

/// A subset campaign refuses shards and dry runs (its inputs depend on its outputs).
pub fn check_options(spec: &CampaignSpec, shard: Shard, dry_run: bool) -> Result<()> {
    if !matches!(spec.rare, Some(RareSpec::Subset { .. })) {
        return Ok(());
    }
    let refuse = |what: &str, value: String, rule: &str| {
        Err(crate::error::InputError::new(what, value, rule).into())
    };
    if shard != Shard::WHOLE {
        return refuse(
            "--shard",
            shard.to_string(),
            "sampler = \"subset\" runs as one shard: each level's seeds are the previous level's best rows, so the levels run in sequence (its chains run in parallel on the threads)",
        );
    }
    if dry_run {
        return refuse(
            "--dry-run",
            "".into(),
            "sampler = \"subset\" has no dry run: the chains' inputs depend on the runs' outputs",
        );
    }
    Ok(())
}

/// The rows on disk: run_id -> (g, the bits of the point's `std_normal_columns`).
type Done = HashMap<u64, (Option<f64>, Vec<u64>)>;

fn read_done(parts: &[std::path::PathBuf], std_normal_columns: &[String]) -> Result<Done> {
    let mut done = Done::new();
    let mut cols = vec!["run_id".to_string(), "limit_g".to_string()];
    cols.extend(std_normal_columns.iter().cloned());
    read_columns(parts, &cols, |c| {
        let id = match c[0] {
            Cell::I64(i) => *i as u64,
            _ => return Err(Error::Check("a row without run_id".into())),
        };
        let bits = c[2..]
            .iter()
            .map(|x| x.f64().unwrap_or(f64::NAN).to_bits())
            .collect();
        done.insert(id, (c[1].f64(), bits));
        Ok(())
    })?;
    Ok(done)
}

/// The runs of a finished subset simulation from its parts alone (`status`, `merge`): the
/// recorded spec's `[subset]` and seed, the rows replayed. `None`: not a subset campaign, or
/// not finished (its result is then every run up to `max_levels`).
pub fn finished_subset_runs(spec_text: &str, files: &[std::path::PathBuf]) -> Result<Option<u64>> {
    let Ok(t) = toml::from_str::<toml::Table>(spec_text) else {
        return Ok(None);
    };
    let c = t.get("campaign");
    let sampler = c.and_then(|c| c.get("sampler")).and_then(|s| s.as_str());
    let seed = c.and_then(|c| c.get("seed")).and_then(|s| s.as_integer());
    let (Some("subset"), Some(seed)) = (sampler, seed) else {
        return Ok(None);
    };
    let Ok(Some(RareSpec::Subset { config, .. })) =
        crate::rare::spec::parse("subset", t.get("subset"), None, &[])
    else {
        return Ok(None);
    };
    let Some(first) = files.first() else {
        return Ok(None);
    };
    let (names, _) = output::read_cells(first).map_err(|e| Error::reading_part(first, e))?;
    let columns: Vec<String> = names
        .into_iter()
        .filter(|n| n.starts_with(STD_NORMAL_PREFIX))
        .collect();
    let done = read_done(files, &columns)?;
    let eval = |p: &Place<'_>| match done.get(&p.run_id) {
        Some((g, bits)) if bits.iter().zip(p.u).all(|(b, u)| *b == u.to_bits()) => Ok(*g),
        _ => Err(NOT_ON_DISK.to_string()),
    };
    Ok(subset::run(&config, columns.len(), seed as u64, &eval)
        .ok()
        .map(|o| o.runs))
}

/// What [`execute_subset`] did.
pub struct SubsetRun {
    /// `None`: the simulation has not finished (replay only, or cancelled).
    pub result: Option<RareResult>,
    pub ran: u64,
}

const NOT_ON_DISK: &str = "(replay: a run not on disk)";
const CANCELLED: &str = "(cancelled)";

/// Run (or, with `replay_only`, only replay) the subset simulation of `spec` in `opts.out_dir`.
pub fn execute_subset(
    spec: &CampaignSpec,
    opts: &Options,
    engine: &dyn Engine,
    replay_only: bool,
) -> Result<SubsetRun> {
    let Some(RareSpec::Subset { limit, config }) = &spec.rare else {
        return Ok(SubsetRun {
            result: None,
            ran: 0,
        });
    };
    let dir = &opts.out_dir;
    let dim = spec.dims.len();
    let columns: Vec<String> = spec
        .dims
        .iter()
        .map(|d| format!("{STD_NORMAL_PREFIX}{}", d.column))
        .collect();
    let done = read_done(&own_parts(dir, spec)?, &columns)?;
    let dists: Vec<_> = spec.dims.iter().map(|d| d.dist.clone()).collect();
    let rows_per_part = spec.output.rows_per_part as usize;
    let buf: Mutex<(Vec<Row>, u64)> = Mutex::new((Vec::new(), 0));
    let write_error: Mutex<Option<Error>> = Mutex::new(None);
    let abort = AtomicBool::new(false);
    let ran = AtomicU64::new(0);
    let trace_dir = spec.output.trace_every_steps.map(|_| dir.as_path());
    if trace_dir.is_some() {
        let t = traces_dir(dir);
        std::fs::create_dir_all(&t).map_err(|e| Error::io("cannot create", &t, e))?;
    }
    let flush = |b: &mut (Vec<Row>, u64)| -> Result<()> {
        if b.0.is_empty() {
            return Ok(());
        }
        let res = match opts.injected_write_fault(b.1) {
            Some(e) => Err(e),
            None => output::write_part(dir, spec, Kind::Runs, Shard::WHOLE, &mut b.0),
        };
        b.0.clear();
        b.1 += 1;
        res.map(|_| ()).map_err(|e| Error::Write {
            what: format!(
                "writing a part in {}{} failed (the parts written so far stay readable; fix the \
                 cause and continue with --resume)",
                dir.display(),
                output::write_probe_note(&e, dir)
            ),
            source: e,
        })
    };
    // The first failure is kept (and returned); the chains see its message and stop.
    let fail = |e: Error| {
        let msg = e.report();
        let mut w = write_error.lock().unwrap();
        if w.is_none() {
            *w = Some(e);
        }
        abort.store(true, Ordering::SeqCst);
        msg
    };
    let eval = |p: &Place<'_>| -> Result<Option<f64>, String> {
        if let Some((g, bits)) = done.get(&p.run_id) {
            if bits.len() != dim || bits.iter().zip(p.u).any(|(b, u)| *b != u.to_bits()) {
                return Err(fail(Error::Check(format!(
                    "run_id {} in {} has another point than this campaign computes for it: the rows were not written by this spec and engine (choose another --out)",
                    p.run_id,
                    dir.display()
                ))));
            }
            return Ok(*g);
        }
        if replay_only {
            return Err(NOT_ON_DISK.into());
        }
        if abort.load(Ordering::Relaxed) {
            return Err(CANCELLED.into());
        }
        if opts
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
        {
            abort.store(true, Ordering::SeqCst);
            return Err(CANCELLED.into());
        }
        let mut inputs = Vec::with_capacity(dim);
        map_point(&dists, p.u, &mut inputs);
        // One physics seed for every run: the limit state must be a function of the point.
        let mut row = evaluate_inputs_keeping(
            spec,
            engine,
            p.run_id,
            spec.seed,
            inputs,
            Kind::Runs,
            trace_dir,
        )
        .map_err(&fail)?;
        let g = limit.g(&row.summary);
        row.rare = Some(RareCells {
            method: Method::Subset,
            level: p.level,
            chain: p.chain,
            step: p.step,
            accepted: g.is_some_and(|g| g <= p.threshold),
            limit_g: g,
            importance_weight: 1.0,
            u: p.u.to_vec(),
        });
        opts.after_run();
        let mut b = buf.lock().unwrap();
        b.0.push(row);
        ran.fetch_add(1, Ordering::Relaxed);
        if b.0.len() >= rows_per_part {
            flush(&mut b).map_err(&fail)?;
        }
        Ok(g)
    };
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("airdrop-chain-{i}"))
        .build()
        .map_err(|source| Error::Threads { threads, source })?;
    let outcome = pool.install(|| subset::run(config, dim, spec.seed, &eval));
    // The rows evaluated before a stop are kept: --resume replays them.
    let last = flush(&mut buf.lock().unwrap());
    if let Some(e) = write_error.into_inner().unwrap() {
        return Err(e);
    }
    last?;
    let ran = ran.into_inner();
    match outcome {
        Ok(o) => {
            let design_point_inputs = o
                .design_point
                .as_ref()
                .map(|u| {
                    spec.dims
                        .iter()
                        .zip(u)
                        .map(|(d, &x)| (d.path.clone(), to_physical(&d.dist, x)))
                        .collect()
                })
                .unwrap_or_default();
            Ok(SubsetRun {
                result: Some(RareResult::Subset {
                    limit: limit.text.clone(),
                    outcome: o,
                    design_point_inputs,
                }),
                ran,
            })
        }
        Err(e) if e == NOT_ON_DISK || e == CANCELLED => Ok(SubsetRun { result: None, ran }),
        Err(e) => Err(Error::Numerical(e)),
    }
}
