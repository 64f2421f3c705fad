//! The rows the `[stop]` rule reads: each result part's run_ids and target columns, cached
//! across checks (parts are immutable once renamed into place), gathered into the prefix data
//! of [`crate::campaign::stop`].

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::campaign::output::{read_cells, Cell};
use crate::campaign::stop::{PrefixData, StopRule};

/// Reads the rule's columns from a directory's result parts, caching each part (parts are
/// immutable once renamed into place).
#[derive(Default)]
pub struct DirReader {
    cache: HashMap<PathBuf, CachedPart>,
}

struct CachedPart {
    ids: Vec<u64>,
    events: Vec<Vec<Option<bool>>>,
    quantiles: Vec<Vec<Option<f64>>>,
}

impl DirReader {
    /// The data of the run_ids below rule.max_runs held by `files` (result parts of any shard),
    /// indexed by run_id up to the highest present.
    pub fn read(&mut self, rule: &StopRule, files: &[PathBuf]) -> std::io::Result<PrefixData> {
        for f in files {
            if !self.cache.contains_key(f) {
                let part = read_part(rule, f)?;
                self.cache.insert(f.clone(), part);
            }
        }
        // Sized by the run_ids present, not by max_runs (which may be in the billions).
        let highest = files
            .iter()
            .flat_map(|f| self.cache[f].ids.iter())
            .filter(|id| **id < rule.max_runs)
            .max();
        let n = highest.map_or(0, |h| *h as usize + 1);
        let mut d = PrefixData {
            present: vec![false; n],
            events: vec![vec![None; n]; rule.events.len()],
            quantiles: vec![vec![None; n]; rule.quantiles.len()],
        };
        for f in files {
            let p = &self.cache[f];
            for (i, id) in p.ids.iter().enumerate() {
                let id = *id as usize;
                if id >= n {
                    continue;
                }
                d.present[id] = true;
                for (t, col) in p.events.iter().enumerate() {
                    d.events[t][id] = col[i];
                }
                for (t, col) in p.quantiles.iter().enumerate() {
                    d.quantiles[t][id] = col[i];
                }
            }
        }
        Ok(d)
    }
}

fn read_part(rule: &StopRule, path: &Path) -> std::io::Result<CachedPart> {
    let (names, rows) = read_cells(path)?;
    let col = |n: &str| names.iter().position(|x| x == n);
    let id = col("run_id").ok_or_else(|| std::io::Error::other("no run_id column"))?;
    let ids = rows
        .iter()
        .map(|r| match r[id] {
            Cell::I64(v) => v as u64,
            _ => u64::MAX,
        })
        .collect();
    let mut events = Vec::new();
    for t in &rule.events {
        let c = col(&t.column).ok_or_else(|| {
            std::io::Error::other(format!("{}: no column {}", path.display(), t.column))
        })?;
        events.push(
            rows.iter()
                .map(|r| match r[c] {
                    Cell::Bool(b) => Some(b),
                    _ => None,
                })
                .collect(),
        );
    }
    let mut quantiles = Vec::new();
    for t in &rule.quantiles {
        let c = col(&t.field).ok_or_else(|| {
            std::io::Error::other(format!("{}: no column {}", path.display(), t.field))
        })?;
        quantiles.push(
            rows.iter()
                .map(|r| r[c].f64().filter(|x| x.is_finite()))
                .collect(),
        );
    }
    Ok(CachedPart {
        ids,
        events,
        quantiles,
    })
}
