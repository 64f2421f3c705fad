//! Sensitivity analysis of a campaign: which inputs drive each output.
//!
//! - [`correlations`] (any design): Spearman's rank correlation, PRCC and SRRC with the rank
//!   model's R2, and SRC with the linear model's R2, on the runs where the output is defined;
//! - [`sobol_indices`] (a complete Saltelli design only): first, total and second-order indices;
//! - [`regional`] (an event): the two-sample Kolmogorov-Smirnov distance of each input between
//!   the runs with and without the event.
//!
//! Every value comes with a seeded percentile-bootstrap 95 % interval (regional: a p-value).
//! A run whose output is undefined (null) is excluded and counted, never filled in; a constant
//! input or output gives a row with a note and no value, never a NaN.

pub mod analysis;
pub mod bootstrap;
pub mod data;
pub mod ks;
pub mod ranks;
pub mod regression;
pub mod sobol;
pub mod table;

use regression::{Linear, Standardised};
use sobol::Layout;

/// What a row measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    Spearman,
    Prcc,
    Srrc,
    /// R2 of the rank regression (input `*`).
    SrrcR2,
    Src,
    /// R2 of the linear regression (input `*`).
    SrcR2,
    SobolFirst,
    SobolTotal,
    /// Input `a,b`.
    SobolSecond,
    KsDistance,
    KsPValue,
}

impl Measure {
    pub fn as_str(self) -> &'static str {
        match self {
            Measure::Spearman => "spearman",
            Measure::Prcc => "prcc",
            Measure::Srrc => "srrc",
            Measure::SrrcR2 => "srrc_r2",
            Measure::Src => "src",
            Measure::SrcR2 => "src_r2",
            Measure::SobolFirst => "sobol_first",
            Measure::SobolTotal => "sobol_total",
            Measure::SobolSecond => "sobol_second",
            Measure::KsDistance => "ks_distance",
            Measure::KsPValue => "ks_p_value",
        }
    }
}

/// The input column of a row that belongs to a whole model (R2).
pub const MODEL_INPUT: &str = "*";

/// One estimate.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Row {
    pub input: String,
    /// The output column (regional sensitivity: the event).
    pub output: String,
    pub measure: Measure,
    /// None with a note where the measure is not defined.
    pub value: Option<f64>,
    pub low: Option<f64>,
    pub high: Option<f64>,
    /// Runs (Sobol: base points) the estimate uses.
    pub n: u64,
    /// Runs left out because the output (or the event) is undefined there.
    pub excluded: u64,
    pub note: Option<String>,
}

impl Row {
    fn noted(
        input: &str,
        output: &str,
        measure: Measure,
        n: u64,
        excluded: u64,
        note: &str,
    ) -> Row {
        Row {
            input: input.to_string(),
            output: output.to_string(),
            measure,
            value: None,
            low: None,
            high: None,
            n,
            excluded,
            note: Some(note.to_string()),
        }
    }
}

/// Bootstrap settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    pub replicates: usize,
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            replicates: bootstrap::DEFAULT_REPLICATES,
            seed: bootstrap::DEFAULT_SEED,
        }
    }
}

/// A named input column (one value per run).
#[derive(Clone, Copy, Debug)]
pub struct Input<'a> {
    pub name: &'a str,
    pub values: &'a [f64],
}

const CORRELATION_MEASURES: [Measure; 4] = [
    Measure::Spearman,
    Measure::Prcc,
    Measure::Srrc,
    Measure::Src,
];

/// Spearman, PRCC, SRRC (+ R2) and SRC (+ R2) of one output on every input.
pub fn correlations(
    inputs: &[Input<'_>],
    output: &str,
    y: &[Option<f64>],
    opts: Options,
) -> Vec<Row> {
    let keep: Vec<usize> = (0..y.len())
        .filter(|&i| y[i].is_some_and(f64::is_finite))
        .collect();
    let n = keep.len() as u64;
    let excluded = y.len() as u64 - n;
    let yv: Vec<f64> = keep.iter().map(|&i| y[i].expect("kept")).collect();
    let mut rows = Vec::new();
    let whole = |rows: &mut Vec<Row>, note: &str| {
        for inp in inputs {
            for m in CORRELATION_MEASURES {
                rows.push(Row::noted(inp.name, output, m, n, excluded, note));
            }
        }
        for m in [Measure::SrrcR2, Measure::SrcR2] {
            rows.push(Row::noted(MODEL_INPUT, output, m, n, excluded, note));
        }
    };
    if keep.len() < 3 {
        whole(&mut rows, "fewer than 3 runs with the output defined");
        return rows;
    }
    if ranks::is_constant(&yv) {
        whole(&mut rows, "the output is constant");
        return rows;
    }
    let xs: Vec<Vec<f64>> = inputs
        .iter()
        .map(|inp| keep.iter().map(|&i| inp.values[i]).collect())
        .collect();
    let varying: Vec<usize> = (0..inputs.len())
        .filter(|&j| !ranks::is_constant(&xs[j]))
        .collect();
    let raw_cols: Vec<&[f64]> = varying
        .iter()
        .map(|&j| xs[j].as_slice())
        .chain([yv.as_slice()])
        .collect();
    let rank_vecs: Vec<Vec<f64>> = raw_cols.iter().map(|c| ranks::average_ranks(c)).collect();
    let rank_cols: Vec<&[f64]> = rank_vecs.iter().map(|c| c.as_slice()).collect();
    let raw = Standardised::new(&raw_cols);
    let ranked = Standardised::new(&rank_cols);
    drop(rank_vecs);
    let point = (
        regression::linear(&ranked.correlation(None)),
        regression::linear(&raw.correlation(None)),
    );
    let reps = bootstrap::replicates(ranked.units(), opts.replicates, opts.seed, |c| {
        (
            regression::linear(&ranked.correlation(Some(c))),
            regression::linear(&raw.correlation(Some(c))),
        )
    });
    let push = |rows: &mut Vec<Row>,
                input: &str,
                m: Measure,
                get: &dyn Fn(&(Linear, Linear)) -> Option<f64>| {
        let value = get(&point);
        let ci = bootstrap::percentile_interval(reps.iter().map(get));
        let note = match value {
            None => Some("not defined (inputs collinear)".to_string()),
            Some(_) => None,
        };
        rows.push(Row {
            input: input.to_string(),
            output: output.to_string(),
            measure: m,
            value,
            low: value.and(ci.map(|c| c.0)),
            high: value.and(ci.map(|c| c.1)),
            n,
            excluded,
            note,
        });
    };
    for (j, inp) in inputs.iter().enumerate() {
        let Some(k) = varying.iter().position(|&v| v == j) else {
            for m in CORRELATION_MEASURES {
                rows.push(Row::noted(
                    inp.name,
                    output,
                    m,
                    n,
                    excluded,
                    "the input is constant",
                ));
            }
            continue;
        };
        push(&mut rows, inp.name, Measure::Spearman, &|l| {
            l.0.correlation[k]
        });
        push(&mut rows, inp.name, Measure::Prcc, &|l| l.0.partial[k]);
        push(&mut rows, inp.name, Measure::Srrc, &|l| l.0.coefficient[k]);
        push(&mut rows, inp.name, Measure::Src, &|l| l.1.coefficient[k]);
    }
    push(&mut rows, MODEL_INPUT, Measure::SrrcR2, &|l| l.0.r2);
    push(&mut rows, MODEL_INPUT, Measure::SrcR2, &|l| l.1.r2);
    rows
}

/// Sobol' indices of one output from a complete Saltelli design (`y` in run_id order, one
/// block of `layout.stride()` runs per base point). A base point with an undefined output in
/// any of its runs is left out whole (its runs counted as excluded).
pub fn sobol_indices(
    layout: Layout,
    inputs: &[&str],
    output: &str,
    y: &[Option<f64>],
    opts: Options,
) -> Vec<Row> {
    let s = layout.stride();
    let mut yv = Vec::with_capacity(y.len());
    let mut excluded = 0u64;
    for block in y.chunks_exact(s) {
        if block.iter().all(|v| v.is_some_and(f64::is_finite)) {
            yv.extend(block.iter().map(|v| v.expect("checked")));
        } else {
            excluded += s as u64;
        }
    }
    let blocks = yv.len() / s;
    let n = blocks as u64;
    let centre = yv.iter().sum::<f64>() / yv.len().max(1) as f64;
    let pairs = layout.pairs();
    let point = sobol::indices(layout, &yv, centre, None);
    let mut rows = Vec::new();
    let Some(point) = point else {
        let note = if blocks < 2 {
            "fewer than 2 base points with the output defined"
        } else {
            "the output is constant"
        };
        for inp in inputs {
            for m in [Measure::SobolFirst, Measure::SobolTotal] {
                rows.push(Row::noted(inp, output, m, n, excluded, note));
            }
        }
        for (i, j) in &pairs {
            let name = format!("{},{}", inputs[*i], inputs[*j]);
            rows.push(Row::noted(
                &name,
                output,
                Measure::SobolSecond,
                n,
                excluded,
                note,
            ));
        }
        return rows;
    };
    let reps = bootstrap::replicates(blocks, opts.replicates, opts.seed, |c| {
        sobol::indices(layout, &yv, centre, Some(c))
    });
    let mut push = |input: String, m: Measure, value: f64, get: &dyn Fn(&sobol::Indices) -> f64| {
        let ci = bootstrap::percentile_interval(reps.iter().map(|r| r.as_ref().map(get)));
        rows.push(Row {
            input,
            output: output.to_string(),
            measure: m,
            value: Some(value),
            low: ci.map(|c| c.0),
            high: ci.map(|c| c.1),
            n,
            excluded,
            note: None,
        });
    };
    for (i, name) in inputs.iter().enumerate() {
        push(
            name.to_string(),
            Measure::SobolFirst,
            point.first[i],
            &|x| x.first[i],
        );
        push(
            name.to_string(),
            Measure::SobolTotal,
            point.total[i],
            &|x| x.total[i],
        );
    }
    for (p, (i, j)) in pairs.iter().enumerate() {
        let name = format!("{},{}", inputs[*i], inputs[*j]);
        push(name, Measure::SobolSecond, point.second[p], &|x| {
            x.second[p]
        });
    }
    rows
}

/// Regional sensitivity of an event: per input, the KS distance between its values in the runs
/// with and without the event and the p-value, ranked by distance (largest first). Runs where
/// the event is undefined are excluded and counted.
pub fn regional(inputs: &[Input<'_>], event: &str, e: &[Option<bool>]) -> Vec<Row> {
    let excluded = e.iter().filter(|v| v.is_none()).count() as u64;
    let n = e.len() as u64 - excluded;
    let mut scored: Vec<(f64, Vec<Row>)> = Vec::new();
    for inp in inputs {
        let mut yes = Vec::new();
        let mut no = Vec::new();
        for (x, v) in inp.values.iter().zip(e) {
            match v {
                Some(true) => yes.push(*x),
                Some(false) => no.push(*x),
                None => {}
            }
        }
        let note = if ranks::is_constant(inp.values) {
            Some("the input is constant")
        } else if yes.is_empty() {
            Some("the event never happens")
        } else if no.is_empty() {
            Some("the event always happens")
        } else {
            None
        };
        let rows = match note.map_or_else(|| ks::two_sample(&mut yes, &mut no).ok_or(""), Err) {
            Ok((d, p)) => {
                let row = |m, v| Row {
                    input: inp.name.to_string(),
                    output: event.to_string(),
                    measure: m,
                    value: Some(v),
                    low: None,
                    high: None,
                    n,
                    excluded,
                    note: None,
                };
                scored.push((
                    d,
                    vec![row(Measure::KsDistance, d), row(Measure::KsPValue, p)],
                ));
                continue;
            }
            Err(note) => [Measure::KsDistance, Measure::KsPValue]
                .map(|m| Row::noted(inp.name, event, m, n, excluded, note))
                .to_vec(),
        };
        scored.push((-1.0, rows));
    }
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    scored.into_iter().flat_map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests;
