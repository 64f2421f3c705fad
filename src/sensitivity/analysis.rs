//! One campaign's analysis: every measure its design supports, for each output and the event.

use crate::sensitivity::data::CampaignData;
use crate::sensitivity::{correlations, regional, sobol_indices, Input, Options, Row};

/// The analysis of one campaign.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Analysis {
    pub sampler: String,
    pub runs: u64,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    /// Outputs left out because no run defines them.
    pub outputs_all_null: Vec<String>,
    pub event: Option<String>,
    /// Whether the Sobol' indices were computed (a complete Saltelli design).
    pub sobol: bool,
    pub bootstrap_replicates: usize,
    pub bootstrap_seed: u64,
    pub rows: Vec<Row>,
}

/// Why the analysis is refused (exit code 2).
pub type Refusal = String;

/// Whether the rows are the complete Saltelli design (run_ids 0 .. runs, each once); else what
/// is missing.
pub fn check_complete_saltelli(data: &CampaignData) -> Result<(), Refusal> {
    let Some((layout, base_points)) = data.saltelli else {
        return Err(format!(
            "the design is sampler = \"{}\": Sobol' indices need a Saltelli design (sampler = \"saltelli\": the A, B and AB_i runs of each base point); from any other sample they are wrong",
            data.sampler
        ));
    };
    let expected = base_points * layout.stride() as u64;
    let mut missing = Vec::new();
    let mut duplicated = Vec::new();
    let mut next = 0u64;
    for (i, &id) in data.run_ids.iter().enumerate() {
        if i > 0 && data.run_ids[i - 1] == id {
            duplicated.push(id);
            continue;
        }
        while next < id.min(expected) {
            missing.push(next);
            next += 1;
        }
        next = id + 1;
    }
    while next < expected {
        missing.push(next);
        next += 1;
    }
    let beyond = data.run_ids.iter().filter(|&&id| id >= expected).count();
    if missing.is_empty() && duplicated.is_empty() && beyond == 0 {
        return Ok(());
    }
    let show = |v: &[u64]| {
        let head: Vec<String> = v.iter().take(10).map(u64::to_string).collect();
        format!(
            "{}{}",
            head.join(", "),
            if v.len() > 10 { ", ..." } else { "" }
        )
    };
    let mut why = Vec::new();
    if !missing.is_empty() {
        let blocks: std::collections::BTreeSet<u64> = missing
            .iter()
            .map(|id| id / layout.stride() as u64)
            .collect();
        why.push(format!(
            "{} of its {expected} runs are missing (run_id {}; {} of {base_points} base points incomplete): finish it with airdrop run --resume",
            missing.len(),
            show(&missing),
            blocks.len()
        ));
    }
    if !duplicated.is_empty() {
        why.push(format!("run_id {} appear twice", show(&duplicated)));
    }
    if beyond > 0 {
        why.push(format!(
            "{beyond} rows have run_ids beyond the design's {expected}"
        ));
    }
    Err(format!(
        "Sobol' indices need the complete Saltelli design: {}",
        why.join("; ")
    ))
}

/// Analyse `data`. `require_sobol`: refuse unless the Sobol' indices can be computed.
pub fn analyze(
    data: &CampaignData,
    opts: Options,
    require_sobol: bool,
) -> Result<Analysis, Refusal> {
    let sobol = match (data.sampler.as_str(), require_sobol) {
        ("saltelli", _) | (_, true) => {
            check_complete_saltelli(data)?;
            true
        }
        _ => false,
    };
    let mut rows = Vec::new();
    let names: Vec<&str> = data.inputs.iter().map(|(n, _)| n.as_str()).collect();
    // Correlations: on a Saltelli design, over its A and B runs (2N points of the scrambled
    // Sobol' sequence), not the AB_i runs, which repeat all but one coordinate.
    let rows_used: Vec<usize> = match data.saltelli.filter(|_| sobol) {
        Some((layout, _)) => {
            let s = layout.stride();
            (0..data.run_ids.len())
                .filter(|i| i % s == 0 || i % s == s - 1)
                .collect()
        }
        None => (0..data.run_ids.len()).collect(),
    };
    let pick = |v: &[f64]| -> Vec<f64> { rows_used.iter().map(|&i| v[i]).collect() };
    let xs: Vec<Vec<f64>> = data.inputs.iter().map(|(_, v)| pick(v)).collect();
    let inputs: Vec<Input<'_>> = names
        .iter()
        .zip(&xs)
        .map(|(name, values)| Input { name, values })
        .collect();
    for (name, y) in &data.outputs {
        let yv: Vec<Option<f64>> = rows_used.iter().map(|&i| y[i]).collect();
        rows.extend(correlations(&inputs, name, &yv, opts));
        if sobol {
            let layout = data.saltelli.expect("checked").0;
            rows.extend(sobol_indices(layout, &names, name, y, opts));
        }
    }
    if let Some((name, e)) = &data.event {
        let ev: Vec<Option<bool>> = rows_used.iter().map(|&i| e[i]).collect();
        rows.extend(regional(&inputs, name, &ev));
    }
    Ok(Analysis {
        sampler: data.sampler.clone(),
        runs: data.run_ids.len() as u64,
        inputs: names.iter().map(|s| s.to_string()).collect(),
        outputs: data.outputs.iter().map(|(n, _)| n.clone()).collect(),
        outputs_all_null: data.all_null.clone(),
        event: data.event.as_ref().map(|(n, _)| n.clone()),
        sobol,
        bootstrap_replicates: opts.replicates,
        bootstrap_seed: opts.seed,
        rows,
    })
}
