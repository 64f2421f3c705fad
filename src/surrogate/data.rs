//! Reading a campaign directory (`DIR/*.parquet`, one row per run) into the rows the networks
//! train on, and the seeded 70/20/10 split.
//!
//! Only rows with status `ok` are used. Rows are ordered by `run_id`, so the result does not
//! depend on how the runs were spread over part files.

use crate::file_metadata as keys;
use crate::pitch_history::PITCH_COLUMN;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use arrow_array::{
    Array, ArrayRef, FixedSizeListArray, Float64Array, Int64Array, LargeStringArray, ListArray,
    StringArray, UInt64Array,
};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use rand::{Rng, SeedableRng};
use sha2::{Digest, Sha256};

use super::spec::{column_of_path, SurrogateSpec};
use crate::error::Error;
use crate::error::InputError;
use crate::outcome::RunStatus;
use crate::scenario::{paths, Scenario};
use crate::summary::SUMMARY_FIELDS;

/// The usable rows of a campaign, ordered by run id.
#[derive(Clone, Debug)]
pub struct Dataset {
    pub dir: PathBuf,
    pub spec: SurrogateSpec,
    pub run_ids: Vec<u64>,
    /// Input column names, in the order of `inputs[row]`.
    pub input_names: Vec<String>,
    pub inputs: Vec<Vec<f64>>,
    pub traction_ratio: Vec<f64>,
    pub status_sequence: Vec<String>,
    /// Pitch history of each row: P points on tau = i / (P - 1).
    pub pitch_deg: Vec<Vec<f64>>,
    /// Rows in the directory, and those skipped because their status was not `ok`.
    pub rows_total: usize,
    pub rows_not_ok: usize,
}

/// The three parts of a split, as row indices into a [`Dataset`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Split {
    pub train: Vec<usize>,
    pub validation: Vec<usize>,
    pub test: Vec<usize>,
}

/// One part file's columns of interest, in file row order.
#[derive(Default)]
struct Raw {
    run_id: Vec<u64>,
    status: Vec<RunStatus>,
    sequence: Vec<Option<String>>,
    pitch: Vec<Option<Vec<f64>>>,
    f64_cols: BTreeMap<String, Vec<Option<f64>>>,
}

fn bad(path: impl Into<String>, value: impl std::fmt::Display, rule: impl Into<String>) -> Error {
    Error::Input(InputError::new(path, value, rule))
}

/// The Parquet part files of `dir`, sorted by name.
pub fn part_files(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let shown = dir.display().to_string();
    let entries = std::fs::read_dir(dir).map_err(|e| {
        bad(
            "DIR",
            &shown,
            format!("must be a readable campaign directory ({e})"),
        )
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "parquet") && p.is_file())
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(bad("DIR", &shown, "holds no *.parquet part file"));
    }
    Ok(files)
}

fn strings(a: &ArrayRef) -> Option<Vec<Option<String>>> {
    if let Some(s) = a.as_any().downcast_ref::<StringArray>() {
        return Some(s.iter().map(|v| v.map(str::to_string)).collect());
    }
    a.as_any()
        .downcast_ref::<LargeStringArray>()
        .map(|s| s.iter().map(|v| v.map(str::to_string)).collect())
}

fn f64_list(values: &ArrayRef) -> Option<Vec<f64>> {
    let v = values.as_any().downcast_ref::<Float64Array>()?;
    // A null inside a history is not a number: NaN, refused later for ok rows.
    Some(v.iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}

fn lists(a: &ArrayRef) -> Option<Vec<Option<Vec<f64>>>> {
    if let Some(l) = a.as_any().downcast_ref::<ListArray>() {
        return (0..l.len())
            .map(|i| {
                if l.is_null(i) {
                    Some(None)
                } else {
                    f64_list(&l.value(i)).map(Some)
                }
            })
            .collect();
    }
    if let Some(l) = a.as_any().downcast_ref::<FixedSizeListArray>() {
        return (0..l.len())
            .map(|i| {
                if l.is_null(i) {
                    Some(None)
                } else {
                    f64_list(&l.value(i)).map(Some)
                }
            })
            .collect();
    }
    None
}

/// Read one part file: its campaign spec text (if any) and its columns.
fn read_part(path: &Path) -> Result<(Option<String>, Raw), Error> {
    let shown = path.display().to_string();
    let parquet = |source| Error::Parquet {
        action: "reading",
        path: path.to_path_buf(),
        source,
    };
    let file = File::open(path).map_err(|e| Error::io("reading", path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(parquet)?;
    let spec_text = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|k| k.key == keys::CAMPAIGN_SPEC))
        .and_then(|k| k.value.clone());
    let reader = builder.build().map_err(parquet)?;
    let mut raw = Raw::default();
    let mut have_pitch = false;
    for batch in reader {
        let batch = batch.map_err(|e| Error::Arrow {
            what: format!("reading {shown}"),
            source: e,
        })?;
        let schema = batch.schema();
        let col = |name: &str| schema.index_of(name).ok().map(|i| batch.column(i).clone());
        // The campaign runner writes run_id as Int64 (never negative); UInt64 is accepted too.
        let run_id = col("run_id")
            .and_then(|a| {
                if let Some(u) = a.as_any().downcast_ref::<UInt64Array>() {
                    return Some(u.values().to_vec());
                }
                let i = a.as_any().downcast_ref::<Int64Array>()?;
                if i.null_count() > 0 || i.values().iter().any(|&v| v < 0) {
                    return None;
                }
                Some(i.values().iter().map(|&v| v as u64).collect())
            })
            .ok_or_else(|| {
                bad(
                    &shown,
                    "",
                    "needs a run_id column (UInt64, or Int64 without nulls or negatives)",
                )
            })?;
        let status = col("status")
            .as_ref()
            .and_then(strings)
            .ok_or_else(|| bad(&shown, "", "needs a Utf8 column status"))?
            .iter()
            .map(|s| RunStatus::parse_cell(s.as_deref()).map_err(|e| bad(&shown, "", e)))
            .collect::<Result<Vec<_>, _>>()?;
        let sequence = match col("status_sequence") {
            Some(a) => {
                strings(&a).ok_or_else(|| bad(&shown, "", "column status_sequence must be Utf8"))?
            }
            None => return Err(bad(&shown, "", "needs a Utf8 column status_sequence")),
        };
        let pitch = match col(PITCH_COLUMN) {
            Some(a) => {
                have_pitch = true;
                lists(&a).ok_or_else(|| {
                    bad(
                        &shown,
                        "",
                        format!("column {PITCH_COLUMN} must be a list of Float64"),
                    )
                })?
            }
            None => vec![None; run_id.len()],
        };
        for (i, field) in schema.fields().iter().enumerate() {
            if let Some(a) = batch.column(i).as_any().downcast_ref::<Float64Array>() {
                raw.f64_cols
                    .entry(field.name().clone())
                    .or_insert_with(|| vec![None; raw.run_id.len()])
                    .extend(a.iter());
            }
        }
        raw.run_id.extend(run_id);
        raw.status.extend(status);
        raw.sequence.extend(sequence);
        raw.pitch.extend(pitch);
        // A column missing from this batch but present in an earlier one: pad with nulls.
        let n = raw.run_id.len();
        for v in raw.f64_cols.values_mut() {
            v.resize(n, None);
        }
    }
    if !have_pitch && !raw.run_id.is_empty() {
        return Err(bad(
            &shown,
            "",
            format!(
                "has no {PITCH_COLUMN} column: run the campaign with [surrogate] \
                 pitch_history_points = P in its spec"
            ),
        ));
    }
    Ok((spec_text, raw))
}

/// The dotted scenario path whose column name is `column`, if any (a column name has its dots
/// replaced by `_`, so every split of the underscores is tried against the scenario).
pub fn scenario_path_of_column(column: &str) -> Option<String> {
    let base = [Scenario::heavy_cargo(), Scenario::missile_line_sail()];
    let parts: Vec<&str> = column.split('_').collect();
    let gaps = parts.len() - 1;
    if gaps > 12 {
        return None;
    }
    for mask in 0u32..(1 << gaps) {
        let mut path = parts[0].to_string();
        for (g, p) in parts[1..].iter().enumerate() {
            path.push(if mask & (1 << g) != 0 { '.' } else { '_' });
            path.push_str(p);
        }
        if base
            .iter()
            .any(|s| paths::check_numeric_path(s, &path).is_ok())
        {
            return Some(path);
        }
    }
    None
}

/// Is this Float64 column one of the engine's outputs rather than a dispersed input?
fn is_output_column(name: &str) -> bool {
    SUMMARY_FIELDS.iter().any(|f| f.name == name)
}

/// Load `dir`. `spec_override` replaces the `[surrogate]` table found in the metadata.
pub fn load_campaign(dir: &Path, spec_override: Option<&SurrogateSpec>) -> Result<Dataset, Error> {
    let files = part_files(dir)?;
    let mut spec_text = None;
    let mut all = Raw::default();
    for f in &files {
        let (text, raw) = read_part(f)?;
        if spec_text.is_none() {
            spec_text = text;
        }
        let n0 = all.run_id.len();
        for (name, v) in raw.f64_cols {
            let col = all.f64_cols.entry(name).or_insert_with(|| vec![None; n0]);
            col.extend(v);
        }
        all.run_id.extend(raw.run_id);
        all.status.extend(raw.status);
        all.sequence.extend(raw.sequence);
        all.pitch.extend(raw.pitch);
        let n = all.run_id.len();
        for v in all.f64_cols.values_mut() {
            v.resize(n, None);
        }
    }
    let spec = match (spec_override, &spec_text) {
        (Some(s), _) => {
            s.validate()?;
            s.clone()
        }
        (None, Some(text)) => SurrogateSpec::from_campaign_toml(text, keys::CAMPAIGN_SPEC)?,
        (None, None) => SurrogateSpec::default(),
    };

    // Input columns: the spec's, or every Float64 column that names a scenario field.
    let input_names: Vec<String> = match &spec.inputs {
        Some(list) => {
            let mut names = Vec::new();
            for p in list {
                let c = column_of_path(p);
                if !all.f64_cols.contains_key(&c) {
                    return Err(bad(
                        "surrogate.inputs",
                        p,
                        format!("has no Float64 column {c} in {}", dir.display()),
                    ));
                }
                names.push(c);
            }
            names
        }
        None => all
            .f64_cols
            .keys()
            .filter(|n| !is_output_column(n) && scenario_path_of_column(n).is_some())
            .cloned()
            .collect(),
    };
    if input_names.is_empty() {
        return Err(bad(
            "DIR",
            dir.display(),
            "has no dispersed input column (a Float64 column named after a scenario path)",
        ));
    }
    let k_col = column_of_path(&spec.traction_ratio_input);
    let k_values = all.f64_cols.get(&k_col).ok_or_else(|| {
        bad(
            "surrogate.traction_ratio_input",
            &spec.traction_ratio_input,
            format!("has no Float64 column {k_col} in {}", dir.display()),
        )
    })?;

    let mut order: Vec<usize> = (0..all.run_id.len()).collect();
    order.sort_by_key(|&i| all.run_id[i]);
    if order
        .windows(2)
        .any(|w| all.run_id[w[0]] == all.run_id[w[1]])
    {
        return Err(bad("DIR", dir.display(), "holds a run_id twice"));
    }
    let mut ds = Dataset {
        dir: dir.to_path_buf(),
        spec: spec.clone(),
        run_ids: Vec::new(),
        input_names: input_names.clone(),
        inputs: Vec::new(),
        traction_ratio: Vec::new(),
        status_sequence: Vec::new(),
        pitch_deg: Vec::new(),
        rows_total: all.run_id.len(),
        rows_not_ok: 0,
    };
    let mut points: Option<usize> = spec.pitch_history_points;
    for i in order {
        let id = all.run_id[i];
        if all.status[i] != RunStatus::Ok {
            ds.rows_not_ok += 1;
            continue;
        }
        let row_err = |what: &str| bad(format!("run_id {id}"), "", what.to_string());
        let mut x = Vec::with_capacity(input_names.len());
        for n in &input_names {
            match all.f64_cols[n][i] {
                Some(v) if v.is_finite() => x.push(v),
                _ => return Err(row_err(&format!("an ok run needs a finite {n}"))),
            }
        }
        let k = match k_values[i] {
            Some(v) if v.is_finite() => v,
            _ => return Err(row_err(&format!("an ok run needs a finite {k_col}"))),
        };
        let seq = all.sequence[i]
            .clone()
            .filter(|s| !s.is_empty())
            .ok_or_else(|| row_err("an ok run needs a status_sequence"))?;
        let pitch = all.pitch[i]
            .clone()
            .ok_or_else(|| row_err(&format!("an ok run needs a {PITCH_COLUMN}")))?;
        let p = *points.get_or_insert(pitch.len());
        if pitch.len() != p || p < 2 {
            return Err(row_err(&format!(
                "{PITCH_COLUMN} has {} points, expected {p} (every row the same, >= 2)",
                pitch.len()
            )));
        }
        if pitch.iter().any(|v| !v.is_finite()) {
            return Err(row_err(&format!("{PITCH_COLUMN} holds a non-finite value")));
        }
        ds.run_ids.push(id);
        ds.inputs.push(x);
        ds.traction_ratio.push(k);
        ds.status_sequence.push(seq);
        ds.pitch_deg.push(pitch);
    }
    if ds.len() < 10 {
        return Err(bad(
            "DIR",
            dir.display(),
            format!(
                "has {} ok runs; the 70/20/10 split needs at least 10",
                ds.len()
            ),
        ));
    }
    Ok(ds)
}

impl Dataset {
    pub fn len(&self) -> usize {
        self.run_ids.len()
    }
    pub fn is_empty(&self) -> bool {
        self.run_ids.is_empty()
    }
    /// Points per pitch history.
    pub fn pitch_points(&self) -> usize {
        self.pitch_deg[0].len()
    }

    /// The seeded 70/20/10 split: a Fisher-Yates permutation of the rows (ordered by run id),
    /// then the first 70 % train, the next 20 % validation, the rest test (each >= 1 row).
    pub fn split(&self, seed: u64) -> Split {
        let n = self.len();
        let mut idx: Vec<usize> = (0..n).collect();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        for i in (1..n).rev() {
            let j = rng.random_range(0..=i);
            idx.swap(i, j);
        }
        let n_train = ((0.7 * n as f64).round() as usize).clamp(1, n - 2);
        let n_val = ((0.2 * n as f64).round() as usize).clamp(1, n - n_train - 1);
        Split {
            train: idx[..n_train].to_vec(),
            validation: idx[n_train..n_train + n_val].to_vec(),
            test: idx[n_train + n_val..].to_vec(),
        }
    }

    /// A hash of everything the networks learn from, so `eval` can tell whether it is looking
    /// at the training data.
    pub fn fingerprint(&self) -> String {
        let mut h = Sha256::new();
        for n in &self.input_names {
            h.update(n.as_bytes());
            h.update([0]);
        }
        for r in 0..self.len() {
            h.update(self.run_ids[r].to_le_bytes());
            for v in &self.inputs[r] {
                h.update(v.to_bits().to_le_bytes());
            }
            h.update(self.traction_ratio[r].to_bits().to_le_bytes());
            h.update(self.status_sequence[r].as_bytes());
            h.update([0]);
            for v in &self.pitch_deg[r] {
                h.update(v.to_bits().to_le_bytes());
            }
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }
}
