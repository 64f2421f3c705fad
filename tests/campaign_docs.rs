//! docs/campaigns.md stays complete: the summary schema table is the one generated from
//! `SUMMARY_FIELDS`, and every scenario key, distribution and sampler is documented.

use airdrop_mc::scenario::Scenario;

fn doc() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/campaigns.md")).unwrap()
}

#[test]
fn schema_table_is_generated_from_summary_fields() {
    let table = airdrop_mc::summary::markdown_table();
    assert!(
        doc().contains(&table),
        "docs/campaigns.md must contain the generated summary table:\n{table}"
    );
}

fn keys(v: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                keys(v, &p, out);
            }
        }
        toml::Value::Array(a) if a.iter().all(|x| x.is_table()) => {
            for x in a {
                keys(x, prefix, out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}

#[test]
fn every_scenario_key_is_documented() {
    let d = doc();
    let mut all = Vec::new();
    for s in [Scenario::heavy_cargo(), Scenario::missile_line_sail()] {
        keys(&toml::Value::try_from(&s).unwrap(), "", &mut all);
    }
    // Optional keys absent from both shipped scenarios.
    all.extend(
        [
            "payload.pitch_inertia_kgm2",
            "extraction.chute_height_m",
            "wind.gust_band_top_m",
            "line.breaking_strain",
            "line.normal_drag_coefficient",
            "line.tangential_drag_coefficient",
            "canopy.diameter_m",
            "canopy.ea_n",
            "canopy.damping_ratio",
            "bridle.length_m",
        ]
        .map(String::from),
    );
    all.sort();
    all.dedup();
    let missing: Vec<&String> = all
        .iter()
        .filter(|k| !d.contains(&format!("`{k}`")))
        .collect();
    assert!(
        missing.is_empty(),
        "undocumented scenario keys: {missing:?}"
    );
}

#[test]
fn every_campaign_key_distribution_and_sampler_is_documented() {
    let d = doc();
    for k in [
        "campaign.name",
        "campaign.runs",
        "campaign.seed",
        "campaign.sampler",
        "campaign.scramble",
        "campaign.scenario",
        "output.dir",
        "output.rows_per_part",
        "output.part_max_age_s",
        "output.keep_traces",
        "output.trace_every_steps",
        "[surrogate]",
        "surrogate.pitch_history_points",
        "pitch_history_deg",
        "fixed",
        "uniform",
        "normal",
        "truncated_normal",
        "lognormal",
        "triangular",
        "choice",
        "linspace",
        "random",
        "lhs",
        "sobol",
        "grid",
        "subset",
        "importance",
        "subset.limit",
        "importance.limit",
    ] {
        assert!(d.contains(&format!("`{k}`")), "{k} is not documented");
    }
}
