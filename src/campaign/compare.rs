//! Paired comparison of two campaigns (`airdrop compare DIR_A DIR_B`).
//!
//! Under common random numbers (random and LHS samplers, see `sampling`) two campaigns with the
//! same seed, sampler and run_ids give run `i` the same value of every input they share and the
//! same run seed, so `y_B(i) - y_A(i)` is the effect of what differs between them, with most of
//! the sampling noise cancelled. The designs are checked to pair before anything is computed:
//! the metadata (sampler, seed, run count, dispersed paths), completeness, and then every row
//! (same run seed, and every shared input with the same distribution bit-identical).
//!
//! Per output, over the runs where both campaigns define it (null or non-finite on either side:
//! left out, with a count): the paired mean difference with a paired-t 95 % interval,
//! d_bar +- t(0.975, n - 1) s_d / sqrt(n). The paired t is exact for normal differences and
//! asymptotically right for any with finite variance (CLT); campaigns have hundreds to millions
//! of runs. Booleans (line_sail, events) enter as 0/1, which makes the difference that of two
//! paired proportions. The share of runs whose `status_sequence` changed has a Wilson interval.

use crate::file_metadata as keys;
use std::collections::BTreeMap;
use std::path::Path;

use serde_json::{json, Value};
use statrs::distribution::{ContinuousCDF, StudentsT};

use crate::campaign::collect::{completeness, find_parts, Parts};
use crate::campaign::output::{read_cells, Cell};
use crate::campaign::stats::wilson;
use crate::error::{Error, Result};
use crate::outcome::RunStatus;
use crate::summary::{FieldKind, SUMMARY_FIELDS};

/// Confidence of the intervals.
pub const CONFIDENCE: f64 = 0.95;

/// A dispersed input as the metadata records it.
#[derive(Clone, Debug, PartialEq)]
struct Dispersed {
    path: String,
    column: String,
    distribution: String,
}

/// One campaign's result table, by run_id.
struct Side {
    name: String,
    spec_hash: String,
    sampler: String,
    seed: String,
    runs: u64,
    dispersed: Vec<Dispersed>,
    columns: Vec<String>,
    rows: BTreeMap<u64, Vec<Cell>>,
    /// Each row's status (empty when the parts have no status column).
    statuses: BTreeMap<u64, RunStatus>,
}

fn meta(p: &Parts, key: &str, dir: &Path) -> Result<String> {
    p.metadata.get(key).cloned().ok_or_else(|| {
        Error::BadCampaign(format!(
            "{}: no `{key}` metadata: not written by airdrop run",
            dir.display()
        ))
    })
}

fn load(dir: &Path) -> Result<Side> {
    let parts = find_parts(dir)?;
    let (c, _) = completeness(&parts)?;
    if !c.complete {
        return Err(Error::BadCampaign(format!(
            "{} is not complete ({} of {} run_ids missing, {} duplicated, {} unexpected; see airdrop status): a paired comparison needs every run",
            dir.display(),
            c.missing_count,
            c.runs,
            c.duplicate_run_ids.len(),
            c.unexpected_run_ids.len()
        )));
    }
    let dispersed_json = meta(&parts, keys::DISPERSED, dir)?;
    let dispersed: Vec<Dispersed> = serde_json::from_str::<Vec<Value>>(&dispersed_json)
        .map_err(|e| Error::BadCampaign(format!("{}: bad airdrop.dispersed: {e}", dir.display())))?
        .iter()
        .map(|d| Dispersed {
            path: d["path"].as_str().unwrap_or_default().to_string(),
            column: d["column"].as_str().unwrap_or_default().to_string(),
            distribution: d["distribution"].as_str().unwrap_or_default().to_string(),
        })
        .collect();
    let mut columns: Option<Vec<String>> = None;
    let mut rows = BTreeMap::new();
    let mut statuses = BTreeMap::new();
    for f in &parts.files {
        let (names, cells) = read_cells(f).map_err(|e| Error::reading_part(f, e))?;
        let id_col = names
            .iter()
            .position(|n| n == "run_id")
            .ok_or_else(|| Error::BadCampaign(format!("{}: no run_id column", f.display())))?;
        match &columns {
            None => columns = Some(names.clone()),
            Some(c) if *c != names => {
                return Err(Error::BadCampaign(format!(
                    "{}: its columns differ from the other parts'",
                    f.display()
                )))
            }
            Some(_) => {}
        }
        let status_col = names.iter().position(|n| n == "status");
        for r in cells {
            let id = match r[id_col] {
                Cell::I64(v) if v >= 0 => v as u64,
                _ => continue,
            };
            // Rows past an adaptive campaign's stop point are outside its result.
            if id < c.runs {
                if let Some(j) = status_col {
                    let cell = match &r[j] {
                        Cell::Str(s) => Some(s.as_str()),
                        _ => None,
                    };
                    let status = RunStatus::parse_cell(cell).map_err(|e| {
                        Error::BadCampaign(format!("{}: run {id}: {e}", f.display()))
                    })?;
                    statuses.insert(id, status);
                }
                rows.insert(id, r);
            }
        }
    }
    Ok(Side {
        name: parts.campaign_name.clone(),
        spec_hash: parts.spec_hash.clone(),
        sampler: meta(&parts, keys::SAMPLER, dir)?,
        seed: meta(&parts, keys::SEED, dir)?,
        runs: c.runs,
        dispersed,
        columns: columns.unwrap_or_default(),
        rows,
        statuses,
    })
}

fn refuse(why: String) -> Error {
    Error::Unpaired(why)
}

/// The checks of the metadata; returns the inputs both disperse (A's entry, B's entry).
fn check_designs(a: &Side, b: &Side) -> Result<Vec<(Dispersed, Dispersed)>> {
    if a.sampler != b.sampler {
        return Err(refuse(format!(
            "sampler {} against {} (a run_id names another point of another design)",
            a.sampler, b.sampler
        )));
    }
    if a.seed != b.seed {
        return Err(refuse(format!(
            "seed {} against {} (every draw and run seed differs)",
            a.seed, b.seed
        )));
    }
    if a.runs != b.runs {
        return Err(refuse(format!(
            "{} runs against {} (the run_ids differ{})",
            a.runs,
            b.runs,
            if a.sampler == "lhs" {
                "; an LHS design also depends on the run count"
            } else {
                ""
            }
        )));
    }
    let paths = |s: &Side| {
        s.dispersed
            .iter()
            .map(|d| d.path.clone())
            .collect::<Vec<_>>()
    };
    let keyed_by_path = matches!(a.sampler.as_str(), "random" | "lhs");
    if !keyed_by_path && paths(a) != paths(b) {
        return Err(refuse(format!(
            "a {} design's coordinates follow the dispersed paths' order, and they differ: [{}] against [{}] (only random and lhs draws are keyed by path)",
            a.sampler,
            paths(a).join(", "),
            paths(b).join(", ")
        )));
    }
    Ok(a.dispersed
        .iter()
        .filter_map(|da| {
            b.dispersed
                .iter()
                .find(|db| db.path == da.path)
                .map(|db| (da.clone(), db.clone()))
        })
        .collect())
}

/// The row-by-row check: the same run seed, and every shared input with the same distribution
/// bit-identical.
fn check_rows(a: &Side, b: &Side, shared: &[(Dispersed, Dispersed)]) -> Result<()> {
    let col = |s: &Side, name: &str| s.columns.iter().position(|c| c == name);
    let mut pairs = vec![("seed".to_string(), col(a, "seed"), col(b, "seed"))];
    for (da, db) in shared
        .iter()
        .filter(|(da, db)| da.distribution == db.distribution)
    {
        pairs.push((da.column.clone(), col(a, &da.column), col(b, &db.column)));
    }
    for (id, ra) in &a.rows {
        let rb = b.rows.get(id).ok_or_else(|| {
            refuse(format!(
                "run_id {id} is in {} but not in {}",
                a.name, b.name
            ))
        })?;
        for (name, ja, jb) in &pairs {
            if let (Some(ja), Some(jb)) = (ja, jb) {
                if ra[*ja] != rb[*jb] {
                    return Err(refuse(format!(
                        "run {id} has {name} = {} in A and {} in B: the draws are not common (another engine version's draws?)",
                        ra[*ja], rb[*jb]
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Paired statistics of one output.
struct Paired {
    n: u64,
    only_a: u64,
    only_b: u64,
    sum_a: f64,
    sum_b: f64,
    diffs: Vec<f64>,
}

fn value(c: &Cell) -> Option<f64> {
    match c {
        Cell::F64(b) => Some(f64::from_bits(*b)).filter(|x| x.is_finite()),
        Cell::Bool(v) => Some(if *v { 1.0 } else { 0.0 }),
        _ => None,
    }
}

impl Paired {
    fn to_json(&self, name: &str, kind: &str) -> Value {
        let n = self.n as f64;
        let mut j = json!({
            "output": name,
            "kind": kind,
            "n": self.n,
            "defined_in_a_only": self.only_a,
            "defined_in_b_only": self.only_b,
        });
        if self.n == 0 {
            j["note"] = json!("defined in no run of both campaigns");
            return j;
        }
        // Mean first, then the sum of squared deviations (two passes: no cancellation).
        let mean = self.diffs.iter().sum::<f64>() / n;
        j["mean_a"] = json!(self.sum_a / n);
        j["mean_b"] = json!(self.sum_b / n);
        j["mean_difference"] = json!(mean);
        if self.n < 2 {
            j["note"] = json!("one paired run: no interval");
            return j;
        }
        let ss: f64 = self.diffs.iter().map(|d| (d - mean) * (d - mean)).sum();
        let sd = (ss / (n - 1.0)).sqrt();
        let t = StudentsT::new(0.0, 1.0, n - 1.0)
            .expect("n - 1 >= 1 degrees of freedom")
            .inverse_cdf(0.5 + CONFIDENCE / 2.0);
        let half = t * sd / n.sqrt();
        j["sd_difference"] = json!(sd);
        j["low"] = json!(mean - half);
        j["high"] = json!(mean + half);
        j
    }
}

/// Compare two complete campaign directories; the JSON object `airdrop compare --json` prints.
pub fn compare(dir_a: &Path, dir_b: &Path) -> Result<Value> {
    let a = load(dir_a)?;
    let b = load(dir_b)?;
    let shared = check_designs(&a, &b)?;
    check_rows(&a, &b, &shared)?;

    // Outputs: the summary's doubles and booleans, then the events both declare.
    let mut outputs: Vec<(String, &str)> = SUMMARY_FIELDS
        .iter()
        .filter_map(|f| match f.kind {
            FieldKind::F64 => Some((f.name.to_string(), "double")),
            FieldKind::Bool => Some((f.name.to_string(), "boolean")),
            _ => None,
        })
        .collect();
    let events = |s: &Side| -> Vec<String> {
        s.columns
            .iter()
            .filter(|c| c.starts_with("event_"))
            .cloned()
            .collect()
    };
    let (ev_a, ev_b) = (events(&a), events(&b));
    outputs.extend(
        ev_a.iter()
            .filter(|e| ev_b.contains(e))
            .map(|e| (e.clone(), "event")),
    );
    let col = |s: &Side, name: &str| s.columns.iter().position(|c| c == name);
    let mut stats = Vec::new();
    for (name, kind) in &outputs {
        let (Some(ja), Some(jb)) = (col(&a, name), col(&b, name)) else {
            continue;
        };
        let mut p = Paired {
            n: 0,
            only_a: 0,
            only_b: 0,
            sum_a: 0.0,
            sum_b: 0.0,
            diffs: Vec::with_capacity(a.rows.len()),
        };
        for (id, ra) in &a.rows {
            let rb = &b.rows[id];
            match (value(&ra[ja]), value(&rb[jb])) {
                (Some(x), Some(y)) => {
                    p.n += 1;
                    p.sum_a += x;
                    p.sum_b += y;
                    p.diffs.push(y - x);
                }
                (Some(_), None) => p.only_a += 1,
                (None, Some(_)) => p.only_b += 1,
                (None, None) => {}
            }
        }
        stats.push(p.to_json(name, kind));
    }

    // Status sequences and statuses, run by run.
    let (sa, sb) = (col(&a, "status_sequence"), col(&b, "status_sequence"));
    let (mut seq_changed, mut status_changed) = (0u64, 0u64);
    // Keyed by name, so the transitions are listed in the order of their names.
    let mut transitions: BTreeMap<(&str, &str), u64> = BTreeMap::new();
    for (id, ra) in &a.rows {
        let rb = &b.rows[id];
        if let (Some(ja), Some(jb)) = (sa, sb) {
            if ra[ja] != rb[jb] {
                seq_changed += 1;
            }
        }
        if let (Some(x), Some(y)) = (a.statuses.get(id), b.statuses.get(id)) {
            if x != y {
                status_changed += 1;
                *transitions.entry((x.as_str(), y.as_str())).or_default() += 1;
            }
        }
    }
    let n = a.rows.len() as u64;
    let share = |x: u64| {
        let (lo, hi) = wilson(x, n, 1.959963984540054).unwrap_or((0.0, 1.0));
        json!({"runs": x, "share": x as f64 / n.max(1) as f64, "low": lo, "high": hi})
    };
    let only = |x: &Side, y: &Side| -> Vec<String> {
        x.dispersed
            .iter()
            .filter(|d| !y.dispersed.iter().any(|e| e.path == d.path))
            .map(|d| d.path.clone())
            .collect()
    };
    Ok(json!({
        "a": {"dir": dir_a.display().to_string(), "campaign_name": a.name, "spec_hash": a.spec_hash},
        "b": {"dir": dir_b.display().to_string(), "campaign_name": b.name, "spec_hash": b.spec_hash},
        "sampler": a.sampler,
        "seed": a.seed.parse::<u64>().map(Value::from).unwrap_or(Value::from(a.seed.clone())),
        "runs": n,
        "confidence": CONFIDENCE,
        "interval": "paired t: mean difference +- t(0.975, n - 1) sd / sqrt(n), over the runs where both define the output",
        "shared_inputs": shared.iter().map(|(da, db)| json!({
            "path": da.path,
            "distribution_a": da.distribution,
            "distribution_b": db.distribution,
            "common_values": da.distribution == db.distribution,
        })).collect::<Vec<_>>(),
        "inputs_only_in_a": only(&a, &b),
        "inputs_only_in_b": only(&b, &a),
        "status_sequence_changed": share(seq_changed),
        "status_changed": share(status_changed),
        "status_transitions": transitions.iter().map(|((x, y), k)| json!({"a": x, "b": y, "runs": k})).collect::<Vec<_>>(),
        "outputs": stats,
    }))
}

/// The comparison as a terminal table.
pub fn render(j: &Value) -> String {
    let mut s = format!(
        "paired comparison: B = {} ({}) minus A = {} ({}), {} runs, sampler {}, seed {}\n",
        j["b"]["campaign_name"].as_str().unwrap_or(""),
        j["b"]["dir"].as_str().unwrap_or(""),
        j["a"]["campaign_name"].as_str().unwrap_or(""),
        j["a"]["dir"].as_str().unwrap_or(""),
        j["runs"],
        j["sampler"].as_str().unwrap_or(""),
        j["seed"]
    );
    let list = |v: &Value| {
        let items: Vec<&str> = v
            .as_array()
            .map(|a| a.iter().filter_map(|x| x.as_str()).collect())
            .unwrap_or_default();
        if items.is_empty() {
            "none".to_string()
        } else {
            items.join(", ")
        }
    };
    let differ: Vec<String> = j["shared_inputs"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter(|d| d["common_values"] == json!(false))
                .map(|d| {
                    format!(
                        "{} ({} -> {})",
                        d["path"].as_str().unwrap_or(""),
                        d["distribution_a"].as_str().unwrap_or(""),
                        d["distribution_b"].as_str().unwrap_or("")
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    s.push_str(&format!(
        "inputs only in A: {}; only in B: {}; shared with another distribution: {}\n",
        list(&j["inputs_only_in_a"]),
        list(&j["inputs_only_in_b"]),
        if differ.is_empty() {
            "none".into()
        } else {
            differ.join(", ")
        }
    ));
    for (key, what) in [
        ("status_sequence_changed", "status sequence changed"),
        ("status_changed", "status changed"),
    ] {
        let v = &j[key];
        s.push_str(&format!(
            "{what}: {} of {} runs ({:.4}; 95% Wilson [{:.4}, {:.4}])\n",
            v["runs"],
            j["runs"],
            v["share"].as_f64().unwrap_or(0.0),
            v["low"].as_f64().unwrap_or(0.0),
            v["high"].as_f64().unwrap_or(0.0)
        ));
    }
    if let Some(t) = j["status_transitions"].as_array() {
        for x in t {
            s.push_str(&format!(
                "  {} -> {}: {}\n",
                x["a"].as_str().unwrap_or(""),
                x["b"].as_str().unwrap_or(""),
                x["runs"]
            ));
        }
    }
    s.push_str(
        "mean difference B - A with its 95% paired-t interval, over the runs where both define the output:\n",
    );
    s.push_str(&format!(
        "  {:<28} {:>6} {:>14} {:>14} {:>14} {:>14} {:>14}\n",
        "output", "n", "mean A", "mean B", "B - A", "low", "high"
    ));
    let num = |v: &Value| match v.as_f64() {
        Some(x) => format!("{x:.6}"),
        None => "-".into(),
    };
    for o in j["outputs"].as_array().into_iter().flatten() {
        let mut line = format!(
            "  {:<28} {:>6} {:>14} {:>14} {:>14} {:>14} {:>14}",
            o["output"].as_str().unwrap_or(""),
            o["n"].as_u64().unwrap_or(0),
            num(&o["mean_a"]),
            num(&o["mean_b"]),
            num(&o["mean_difference"]),
            num(&o["low"]),
            num(&o["high"])
        );
        let (oa, ob) = (
            o["defined_in_a_only"].as_u64().unwrap_or(0),
            o["defined_in_b_only"].as_u64().unwrap_or(0),
        );
        if oa + ob > 0 {
            line.push_str(&format!("  (defined in A only: {oa}, in B only: {ob})"));
        }
        s.push_str(&line);
        s.push('\n');
    }
    s
}
