//! The analysis as a terminal table, JSON, or a Parquet table (input, output, measure, value,
//! low, high, n, excluded, note).

use crate::file_metadata as keys;
use std::path::Path;

use crate::output::table::{write_parquet, Column, ColumnData};
use crate::sensitivity::analysis::Analysis;
use crate::sensitivity::{Measure, Row, MODEL_INPUT};

/// The rows as Parquet columns.
pub fn columns(rows: &[Row]) -> Vec<Column> {
    let s = |f: &dyn Fn(&Row) -> String| ColumnData::Str(rows.iter().map(|r| Some(f(r))).collect());
    let x = |f: &dyn Fn(&Row) -> Option<f64>| ColumnData::F64(rows.iter().map(f).collect());
    vec![
        Column::new("input", "-", s(&|r| r.input.clone())),
        Column::new("output", "-", s(&|r| r.output.clone())),
        Column::new("measure", "-", s(&|r| r.measure.as_str().to_string())),
        Column::new("value", "", x(&|r| r.value)),
        Column::new("low", "", x(&|r| r.low)),
        Column::new("high", "", x(&|r| r.high)),
        Column::new(
            "n",
            "",
            ColumnData::I64(rows.iter().map(|r| Some(r.n as i64)).collect()),
        ),
        Column::new(
            "excluded",
            "",
            ColumnData::I64(rows.iter().map(|r| Some(r.excluded as i64)).collect()),
        ),
        Column::new(
            "note",
            "-",
            ColumnData::Str(rows.iter().map(|r| r.note.clone()).collect()),
        ),
    ]
}

/// Write the table (atomically: a temporary file renamed into place).
pub fn write(path: &Path, a: &Analysis) -> std::io::Result<()> {
    let md = vec![
        (keys::KIND.to_string(), "sensitivity".to_string()),
        (keys::SAMPLER.to_string(), a.sampler.clone()),
        (
            keys::BOOTSTRAP_REPLICATES.to_string(),
            a.bootstrap_replicates.to_string(),
        ),
        (
            keys::BOOTSTRAP_SEED.to_string(),
            a.bootstrap_seed.to_string(),
        ),
    ];
    write_parquet(path, &columns(&a.rows), &md)
}

fn cell(r: Option<&Row>) -> String {
    match r {
        None => String::new(),
        Some(r) => match (r.value, r.low, r.high) {
            (Some(v), Some(l), Some(h)) => format!("{v:+.3} [{l:+.3}, {h:+.3}]"),
            (Some(v), _, _) => format!("{v:+.3}"),
            (None, _, _) => "-".to_string(),
        },
    }
}

/// The ranking key of an input for one output: ST if computed, else |PRCC|.
fn rank_key(rows: &[&Row], input: &str) -> f64 {
    let get = |m: Measure| {
        rows.iter()
            .find(|r| r.input == input && r.measure == m)
            .and_then(|r| r.value)
    };
    get(Measure::SobolTotal)
        .or_else(|| get(Measure::Prcc).map(f64::abs))
        .unwrap_or(-1.0)
}

/// The terminal table: per output, inputs ranked (by total index, else |PRCC|), each measure
/// with its 95 % interval; notes below.
pub fn render(a: &Analysis) -> String {
    let mut out = format!(
        "sensitivity of {} runs (sampler {}), 95 % percentile-bootstrap intervals ({} replicates, seed {})\n",
        a.runs, a.sampler, a.bootstrap_replicates, a.bootstrap_seed
    );
    let mut measures = vec![
        Measure::Spearman,
        Measure::Prcc,
        Measure::Srrc,
        Measure::Src,
    ];
    if a.sobol {
        measures.extend([Measure::SobolFirst, Measure::SobolTotal]);
    }
    let width = a.inputs.iter().map(|s| s.len()).max().unwrap_or(5).max(5);
    for o in &a.outputs {
        let rows: Vec<&Row> = a
            .rows
            .iter()
            .filter(|r| {
                &r.output == o && r.measure != Measure::KsDistance && r.measure != Measure::KsPValue
            })
            .collect();
        let Some(first) = rows.first() else { continue };
        out.push_str(&format!(
            "\n{o}: {} runs{}\n",
            first.n,
            if first.excluded > 0 {
                format!(", {} excluded (output undefined)", first.excluded)
            } else {
                String::new()
            }
        ));
        if let Some(s) = rows.iter().find(|r| r.measure == Measure::SobolFirst) {
            out.push_str(&format!(
                "  Sobol' indices from {} base points{}\n",
                s.n,
                if s.excluded > 0 {
                    format!(" ({} runs of incomplete base points excluded)", s.excluded)
                } else {
                    String::new()
                }
            ));
        }
        out.push_str(&format!("  {:width$}", "input"));
        for m in &measures {
            out.push_str(&format!("  {:>24}", m.as_str()));
        }
        out.push('\n');
        let mut inputs = a.inputs.clone();
        inputs.sort_by(|x, y| rank_key(&rows, y).total_cmp(&rank_key(&rows, x)));
        let mut notes: Vec<String> = Vec::new();
        for i in &inputs {
            out.push_str(&format!("  {i:width$}"));
            for m in &measures {
                let r = rows
                    .iter()
                    .find(|r| &r.input == i && r.measure == *m)
                    .copied();
                if let Some(n) = r.and_then(|r| r.note.as_ref()) {
                    let line = format!("{i}: {n}");
                    if !notes.contains(&line) {
                        notes.push(line);
                    }
                }
                out.push_str(&format!("  {:>24}", cell(r)));
            }
            out.push('\n');
        }
        for (m, label) in [
            (Measure::SrrcR2, "R2 of the rank regression"),
            (Measure::SrcR2, "R2 of the linear regression"),
        ] {
            if let Some(r) = rows
                .iter()
                .find(|r| r.input == MODEL_INPUT && r.measure == m)
            {
                out.push_str(&format!("  {label}: {}\n", cell(Some(r))));
            }
        }
        let second: Vec<&&Row> = rows
            .iter()
            .filter(|r| r.measure == Measure::SobolSecond)
            .collect();
        if !second.is_empty() {
            out.push_str("  second-order indices:");
            for r in second {
                out.push_str(&format!("  {} {}", r.input, cell(Some(r))));
            }
            out.push('\n');
        }
        for n in notes {
            out.push_str(&format!("  note: {n}\n"));
        }
    }
    if let Some(e) = &a.event {
        let rows: Vec<&Row> = a
            .rows
            .iter()
            .filter(|r| &r.output == e && r.measure == Measure::KsDistance)
            .collect();
        if let Some(first) = rows.first() {
            out.push_str(&format!(
                "\nregional sensitivity of the event {e}: {} runs{}; two-sample Kolmogorov-Smirnov distance between the runs with and without it\n",
                first.n,
                if first.excluded > 0 { format!(", {} excluded (event undefined)", first.excluded) } else { String::new() }
            ));
            out.push_str(&format!(
                "  {:width$}  {:>11}  {:>10}\n",
                "input", "ks_distance", "p_value"
            ));
            for r in rows {
                let p = a
                    .rows
                    .iter()
                    .find(|q| {
                        q.output == *e && q.input == r.input && q.measure == Measure::KsPValue
                    })
                    .and_then(|q| q.value);
                match (r.value, p) {
                    (Some(d), Some(p)) => {
                        out.push_str(&format!("  {:width$}  {d:>11.3}  {p:>10.2e}\n", r.input))
                    }
                    _ => out.push_str(&format!(
                        "  {:width$}  {:>11}  {:>10}  {}\n",
                        r.input,
                        "-",
                        "-",
                        r.note.as_deref().unwrap_or("")
                    )),
                }
            }
        }
    }
    for o in &a.outputs_all_null {
        out.push_str(&format!(
            "\nnote: {o} is undefined (null) in every run: left out\n"
        ));
    }
    out
}
