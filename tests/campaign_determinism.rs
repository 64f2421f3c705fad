//! Results depend only on (spec, run_id): the same campaign with 1 and 2 threads, and as 3
//! shards sharing a directory, gives identical tables (hash of the table sorted by run_id), for
//! the physics engine and for a synthetic engine that fills every column kind.

mod campaign_common;

use airdrop_mc::campaign::output::Cell;
use airdrop_mc::campaign::{run_campaign, CampaignSpec, Engine, Options, Physics, Shard};
use airdrop_mc::outcome::RunStatus;
use airdrop_mc::run::Workspace;
use airdrop_mc::scenario::{paths, Scenario};
use airdrop_mc::summary::Summary;
use campaign_common::*;

/// Deterministic outputs computed from the inputs and the seed, touching every kind of column
/// (doubles, booleans, strings, lists, nulls) and every status.
struct Synthetic;

impl Engine for Synthetic {
    fn evaluate(&self, s: &Scenario, seed: u64, _ws: &mut Workspace) -> Summary {
        let k = paths::get_f64(s, "extraction.traction_ratio").unwrap();
        let mu = paths::get_f64(s, "bay.friction").unwrap();
        let status = match seed % 11 {
            0 => RunStatus::Diverged,
            1 => RunStatus::NoExit,
            _ => RunStatus::Ok,
        };
        Summary {
            status,
            error: (status != RunStatus::Ok).then(|| format!("synthetic {status}")),
            status_sequence: Some("FLAT_FLOOR>TIP_BREAK>CLEAR".to_string()),
            status_change_times_s: vec![0.0, k, k + mu],
            departure_time_s: Some(1.0 / k + (seed % 1000) as f64 * 1e-6),
            danger_clearance_m: Some(k - 0.3),
            line_sail: (!seed.is_multiple_of(5)).then_some(seed.is_multiple_of(3)),
            peak_line_tension_n: Some(1e5 * mu),
            ..Summary::default()
        }
    }
}

fn run_dir(
    spec: &CampaignSpec,
    name: &str,
    threads: usize,
    shards: u64,
    engine: &dyn Engine,
) -> (usize, String) {
    let dir = fresh_dir(name);
    for k in 1..=shards {
        let mut o = Options::new(&dir);
        o.threads = Some(threads);
        o.shard = Shard { k, n: shards };
        let r = run_campaign(spec, &o, engine).unwrap_or_else(|e| panic!("{e}"));
        assert!(r.manifest.complete, "shard {k}/{shards} complete");
        assert_eq!(r.manifest.shard_runs, Shard { k, n: shards }.len(spec.runs));
    }
    // Every run_id exactly once.
    let ids = run_ids(&dir);
    assert_eq!(ids, (0..spec.runs as i64).collect::<Vec<_>>(), "{name}");
    table_hash(&dir)
}

fn check_same_everywhere(spec: &CampaignSpec, tag: &str, engine: &dyn Engine) {
    let one = run_dir(spec, &format!("det-{tag}-1t"), 1, 1, engine);
    let two = run_dir(spec, &format!("det-{tag}-2t"), 2, 1, engine);
    let shards = run_dir(spec, &format!("det-{tag}-3s"), 2, 3, engine);
    assert_eq!(one.0 as u64, spec.runs);
    assert_eq!(one, two, "{tag}: 1 vs 2 threads");
    assert_eq!(one, shards, "{tag}: 1 thread vs 3 shards");
}

#[test]
fn physics_rows_identical_across_threads_and_shards() {
    for sampler in ["lhs", "sobol", "random"] {
        let s = spec(&heavy_spec_text(&format!("det-{sampler}"), 24, sampler, 5));
        check_same_everywhere(&s, sampler, &Physics);
    }
}

#[test]
fn synthetic_rows_identical_across_threads_and_shards() {
    let s = spec(&heavy_spec_text("det-syn", 40, "lhs", 6));
    check_same_everywhere(&s, "syn", &Synthetic);
}

/// The recorded inputs and seed are the sampler's for that run_id, and the row holds every
/// summary field under its own name.
#[test]
fn rows_hold_the_sampled_inputs_and_seed() {
    let s = spec(&heavy_spec_text("det-inputs", 12, "sobol", 5));
    let dir = fresh_dir("det-inputs");
    run_campaign(&s, &Options::new(&dir), &Synthetic).unwrap();
    let (names, rows) = read_dir_table(&dir);
    let sampler = s.sampler();
    for f in airdrop_mc::summary::SUMMARY_FIELDS {
        assert!(
            names.iter().any(|n| n == f.name),
            "missing column {}",
            f.name
        );
    }
    assert_eq!(&names[..4], &["run_id", "seed", "status", "error"]);
    for r in &rows {
        let Cell::I64(id) = r[0] else { panic!() };
        let mut inputs = Vec::new();
        sampler.inputs(id as u64, &mut inputs);
        assert_eq!(r[1], Cell::U64(sampler.run_seed(id as u64)));
        for (d, dim) in s.dims.iter().enumerate() {
            let c = names.iter().position(|n| *n == dim.column).unwrap();
            assert_eq!(r[c].f64(), Some(inputs[d]), "run {id} {}", dim.path);
        }
    }
}

/// The end-of-campaign summary agrees with the table it summarises: status counts, the two
/// proportions (and their Wilson intervals), and percentiles within the sketch's accuracy.
#[test]
fn summary_agrees_with_the_table() {
    use airdrop_mc::campaign::stats::{wilson, SKETCH_ALPHA, Z95};
    let s = spec(&heavy_spec_text("det-summary", 64, "lhs", 10));
    let dir = fresh_dir("det-summary");
    let r = run_campaign(&s, &Options::new(&dir), &Synthetic).unwrap();
    let (names, rows) = read_dir_table(&dir);
    let col = |n: &str| names.iter().position(|x| x == n).unwrap();
    let mut statuses = std::collections::BTreeMap::new();
    let (mut sail, mut sail_known, mut strike, mut strike_known) = (0, 0, 0, 0);
    let mut dep = Vec::new();
    for row in &rows {
        if let Cell::Str(st) = &row[col("status")] {
            *statuses.entry(st.clone()).or_insert(0u64) += 1;
        }
        if let Cell::Bool(b) = row[col("line_sail")] {
            sail_known += 1;
            sail += b as u64;
        }
        if let Some(c) = row[col("danger_clearance_m")].f64() {
            strike_known += 1;
            strike += (c < 0.0) as u64;
        }
        if let Some(t) = row[col("departure_time_s")].f64() {
            dep.push(t);
        }
    }
    assert_eq!(r.stats.status_counts, statuses);
    assert!(
        statuses.len() >= 3,
        "the synthetic engine produces several statuses"
    );
    assert_eq!(
        (r.stats.line_sail.hits, r.stats.line_sail.known),
        (sail, sail_known)
    );
    assert_eq!(
        (r.stats.danger_strike.hits, r.stats.danger_strike.known),
        (strike, strike_known)
    );
    assert!(sail > 0 && sail < sail_known && strike > 0 && strike < strike_known);
    let text = r.render();
    let (lo, hi) = wilson(sail, sail_known, Z95).unwrap();
    assert!(text.contains(&format!("[{lo:.4}, {hi:.4}]")), "{text}");
    dep.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let exact = dep[(0.5 * (dep.len() - 1) as f64).floor() as usize];
    let (_, sk) = r
        .stats
        .metrics
        .iter()
        .find(|(n, _)| *n == "departure_time_s")
        .unwrap();
    let est = sk.quantile(0.5).unwrap();
    assert!(
        (est - exact).abs() <= SKETCH_ALPHA * exact.abs() * (1.0 + 1e-9),
        "{est} vs {exact}"
    );
    // The manifest says the same.
    assert_eq!(r.manifest.status_counts, statuses);
    assert_eq!(r.manifest.rows, 64);
}

/// Field metadata carries units; file metadata the spec, its hash, versions and schema version.
#[test]
fn parts_carry_units_and_campaign_metadata() {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let s = spec(&heavy_spec_text("det-meta", 5, "random", 5));
    let dir = fresh_dir("det-meta");
    run_campaign(&s, &Options::new(&dir), &Physics).unwrap();
    let part = dir.join(&parquet_files(&dir)[0]);
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&part).unwrap()).unwrap();
    let schema = b.schema();
    let unit = |n: &str| schema.field_with_name(n).unwrap().metadata()["unit"].clone();
    assert_eq!(unit("line_ea_n"), "N");
    assert_eq!(unit("wind_gust_max_mps"), "m/s");
    assert_eq!(unit("departure_time_s"), "s");
    assert_eq!(unit("peak_line_tension_n"), "N");
    // Identity columns every reader maps: run_id Int64, seed UInt64 (Spark 3.2 and later read
    // it as decimal(20, 0)), neither nullable.
    for (name, ty) in [
        ("run_id", arrow_schema::DataType::Int64),
        ("seed", arrow_schema::DataType::UInt64),
    ] {
        let f = schema.field_with_name(name).unwrap();
        assert_eq!((f.data_type(), f.is_nullable()), (&ty, false), "{name}");
    }
    let md = airdrop_mc::campaign::output::read_metadata(&part).unwrap();
    assert_eq!(md["airdrop.campaign_spec"], s.text);
    assert_eq!(md["airdrop.spec_hash"], s.hash);
    assert_eq!(md["airdrop.schema_version"], "1");
    assert_eq!(md["airdrop.engine_version"], env!("CARGO_PKG_VERSION"));
    assert!(!md["airdrop.git_revision"].is_empty());
}

/// A part closes at `rows_per_part` rows or when its first row is `part_max_age_s` old: parts
/// closed by age (slow runs), by count, or the whole campaign in one part hold the same table.
#[test]
fn parts_closed_by_age_or_count_hold_the_same_table() {
    let text = heavy_spec_text("det-age", 24, "random", 1000);
    let by_age = spec(&text.replace(
        "rows_per_part = 1000",
        "rows_per_part = 1000\npart_max_age_s = 0.05",
    ));
    let dir = fresh_dir("det-age-slow");
    let mut o = Options::new(&dir);
    o.threads = Some(2);
    o.test_hooks.run_delay = std::time::Duration::from_millis(30);
    let r = run_campaign(&by_age, &o, &Synthetic).unwrap_or_else(|e| panic!("{e}"));
    assert!(r.manifest.complete);
    let parts = r.manifest.parts.len();
    // 24 runs of at least 30 ms on two threads take at least 360 ms: parts of 50 ms hold a few
    // rows each, so there are several, none with every row.
    assert!(parts >= 3, "{parts} parts: {:?}", r.manifest.parts);
    assert!(r.manifest.parts.iter().all(|p| p.rows < 24));
    let aged = table_hash(&dir);
    let one_part = run_dir(&spec(&text), "det-age-one", 2, 1, &Synthetic);
    let one_dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("det-age-one");
    assert_eq!(parquet_files(&one_dir).len(), 1);
    let by_count = run_dir(
        &spec(&text.replace("rows_per_part = 1000", "rows_per_part = 5")),
        "det-age-count",
        2,
        1,
        &Synthetic,
    );
    assert_eq!(aged, one_part, "closed by age vs one part");
    assert_eq!(aged, by_count, "closed by age vs closed by count");
}
