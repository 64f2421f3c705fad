//! The surrogate's data reader, split, determinism and model file.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use airdrop_mc::error::Error;
use airdrop_mc::output::table::{write_parquet, Column, ColumnData};
use airdrop_mc::surrogate::data::{load_campaign, scenario_path_of_column};
use airdrop_mc::surrogate::model::{predict, train_models, SurrogateModel};
use airdrop_mc::surrogate::spec::SurrogateSpec;
use airdrop_mc::surrogate::synthetic::{write_synthetic_campaign, SyntheticOptions};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "airdrop-surrogate-model-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One synthetic campaign and one model trained on it, shared by the tests of this file.
fn trained() -> &'static (PathBuf, SurrogateModel) {
    static T: OnceLock<(PathBuf, SurrogateModel)> = OnceLock::new();
    T.get_or_init(|| {
        let d = temp("shared");
        write_synthetic_campaign(&d, &SyntheticOptions::default()).unwrap();
        let ds = load_campaign(&d, None).unwrap();
        let m = train_models(&ds).unwrap();
        (d, m)
    })
}

fn input_error(r: Result<impl std::fmt::Debug, Error>) -> airdrop_mc::error::InputError {
    match r {
        Err(Error::Input(e)) => e,
        other => panic!("expected an input error, got {other:?}"),
    }
}

#[test]
fn reader_keeps_ok_rows_in_run_order_and_finds_the_dispersed_inputs() {
    let (d, _) = trained();
    let ds = load_campaign(d, None).unwrap();
    assert_eq!(ds.rows_total, 130);
    assert_eq!(ds.rows_not_ok, 10);
    assert_eq!(ds.len(), 120);
    assert!(ds.run_ids.windows(2).all(|w| w[0] < w[1]));
    // Two part files, interleaved by run id: rows come back in run order with their values.
    assert_eq!(ds.run_ids[..4], [0, 1, 2, 3]);
    // Summary columns (departure_time_s, max_pitch_deg) are outputs, not inputs.
    assert_eq!(
        ds.input_names,
        [
            "bay_friction",
            "extraction_traction_ratio",
            "payload_cg_factor"
        ]
    );
    assert_eq!(ds.pitch_points(), 64);
    assert_eq!(ds.spec.pitch_history_points, Some(64));
    // The spec's input list overrides the default.
    let spec = SurrogateSpec {
        inputs: Some(vec!["extraction.traction_ratio".into()]),
        ..SurrogateSpec::default()
    };
    let ds = load_campaign(d, Some(&spec)).unwrap();
    assert_eq!(ds.input_names, ["extraction_traction_ratio"]);
    let spec = SurrogateSpec {
        inputs: Some(vec!["bay.frictoin".into()]),
        ..SurrogateSpec::default()
    };
    let e = input_error(load_campaign(d, Some(&spec)));
    assert_eq!(e.path, "surrogate.inputs");
    assert_eq!(e.value, "bay.frictoin");
}

#[test]
fn column_names_map_back_to_dotted_paths() {
    assert_eq!(
        scenario_path_of_column("payload_cg_factor").as_deref(),
        Some("payload.cg_factor")
    );
    assert_eq!(
        scenario_path_of_column("extraction_traction_ratio").as_deref(),
        Some("extraction.traction_ratio")
    );
    assert_eq!(
        scenario_path_of_column("bay_floor_y_m_2").as_deref(),
        Some("bay.floor_y_m.2")
    );
    assert_eq!(scenario_path_of_column("departure_time_s"), None);
    assert_eq!(scenario_path_of_column("wall_time_s"), None);
}

fn write_rows(dir: &Path, pitch: Option<Vec<Vec<f64>>>, n: usize) {
    let mut cols = vec![
        Column::new("run_id", "-", ColumnData::U64((0..n as u64).collect())),
        Column::new("status", "-", ColumnData::Str(vec![Some("ok".into()); n])),
        Column::new(
            "extraction_traction_ratio",
            "",
            ColumnData::F64((0..n).map(|i| Some(0.1 + 0.1 * i as f64)).collect()),
        ),
        Column::new(
            "status_sequence",
            "-",
            ColumnData::Str(vec![Some("HEEL>CLEAR".into()); n]),
        ),
    ];
    if let Some(p) = pitch {
        cols.push(Column::new(
            "pitch_history_deg",
            "deg",
            ColumnData::ListF64(p),
        ));
    }
    write_parquet(&dir.join("part-0.parquet"), &cols, &[]).unwrap();
}

#[test]
fn reader_refuses_what_it_cannot_use() {
    // No part file.
    let d = temp("empty");
    let e = input_error(load_campaign(&d, None));
    assert!(e.rule.contains("no *.parquet"), "{e}");
    // No pitch history: the message says how to get one.
    let d = temp("nopitch");
    write_rows(&d, None, 12);
    let e = input_error(load_campaign(&d, None));
    assert!(e.rule.contains("pitch_history_points"), "{e}");
    // Histories of different lengths.
    let d = temp("ragged");
    let mut p = vec![vec![0.0; 8]; 12];
    p[5] = vec![0.0; 7];
    write_rows(&d, Some(p), 12);
    let e = input_error(load_campaign(&d, None));
    assert_eq!(e.path, "run_id 5");
    assert!(e.rule.contains("7 points, expected 8"), "{e}");
    // Too few runs to split.
    let d = temp("few");
    write_rows(&d, Some(vec![vec![0.0; 8]; 9]), 9);
    let e = input_error(load_campaign(&d, None));
    assert!(e.rule.contains("at least 10"), "{e}");
}

#[test]
fn split_is_70_20_10_disjoint_and_seeded() {
    let (d, _) = trained();
    let ds = load_campaign(d, None).unwrap();
    let s = ds.split(1);
    assert_eq!(
        (s.train.len(), s.validation.len(), s.test.len()),
        (84, 24, 12)
    );
    let mut all: Vec<usize> = s
        .train
        .iter()
        .chain(&s.validation)
        .chain(&s.test)
        .copied()
        .collect();
    all.sort();
    assert_eq!(all, (0..120).collect::<Vec<_>>());
    assert_eq!(ds.split(1), s, "same seed, same split");
    assert_ne!(ds.split(2).test, s.test, "another seed, another split");
}

#[test]
fn training_is_deterministic_for_a_seed() {
    let (d, m) = trained();
    let ds = load_campaign(d, None).unwrap();
    let again = train_models(&ds).unwrap();
    assert_eq!(
        &again, m,
        "same data and seed: the same model to the last bit"
    );
    let mut ds2 = ds.clone();
    ds2.spec.seed = 2;
    let other = train_models(&ds2).unwrap();
    assert_ne!(other.surrogate_pitch.weights, m.surrogate_pitch.weights);
}

#[test]
fn save_and_load_give_identical_predictions() {
    let (d, m) = trained();
    let f = temp("save").join("model.json");
    m.save(&f).unwrap();
    let loaded = SurrogateModel::load(&f).unwrap();
    assert_eq!(&loaded, m, "every number survives the file");
    let ds = load_campaign(d, None).unwrap();
    assert_eq!(
        loaded.recognise(&ds.pitch_deg).unwrap(),
        m.recognise(&ds.pitch_deg).unwrap()
    );
    let a = loaded.emulate(&ds.inputs).unwrap();
    let b = m.emulate(&ds.inputs).unwrap();
    for (x, y) in a.iter().zip(&b) {
        let bits = |v: &Vec<f64>| v.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x.0), bits(&y.0));
        assert_eq!((x.1, x.2.to_bits()), (y.1, y.2.to_bits()));
    }
    // A file that is not a model is refused as bad input.
    std::fs::write(&f, "{\"format\": \"something else\"}").unwrap();
    let e = input_error(SurrogateModel::load(&f));
    assert_eq!(e.path, "MODEL");
}

#[test]
fn predict_flags_inputs_outside_the_training_ranges() {
    let (_, m) = trained();
    let inside = predict(m, &[("extraction.traction_ratio".into(), 3.0)]).unwrap();
    assert!(inside.outside_training_range.is_empty());
    assert_eq!(inside.defaulted, ["bay.friction", "payload.cg_factor"]);
    assert_eq!(inside.pitch_history_deg.len(), 64);
    // K = 3 is nose up (positive amplitude) in the stand-in, with the HEEL sequence (K >= 2.5).
    assert!(
        inside.pitch_summary().end_deg > 10.0,
        "{:?}",
        inside.pitch_summary()
    );
    assert_eq!(inside.status_sequence, "HEEL>AIRBORNE>CLEAR");
    let outside = predict(
        m,
        &[
            ("extraction.traction_ratio".into(), 8.0),
            ("bay.friction".into(), 0.1),
        ],
    )
    .unwrap();
    assert_eq!(outside.outside_training_range.len(), 1);
    assert_eq!(
        outside.outside_training_range[0].input,
        "extraction.traction_ratio"
    );
    assert!(outside.to_text().contains("outside the training range"));
    let e = input_error(predict(m, &[("bay.frictoin".into(), 0.1)]));
    assert_eq!(e.path, "bay.frictoin");
    assert!(e.rule.contains("not an input"), "{e}");
}

#[test]
fn a_fixed_size_list_history_reads_like_a_list() {
    // The campaign may write the history as FixedSizeList<Float64>(P) instead of List.
    use arrow_array::builder::{FixedSizeListBuilder, Float64Builder};
    use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
    use std::sync::Arc;
    let n = 12;
    let p = 5;
    let mut b = FixedSizeListBuilder::new(Float64Builder::new(), p as i32);
    for i in 0..n {
        for j in 0..p {
            b.values().append_value((i * 10 + j) as f64);
        }
        b.append(true);
    }
    let cols: Vec<(&str, ArrayRef)> = vec![
        (
            "run_id",
            Arc::new(UInt64Array::from((0..n as u64).rev().collect::<Vec<_>>())),
        ),
        ("status", Arc::new(StringArray::from(vec!["ok"; n]))),
        (
            "extraction_traction_ratio",
            Arc::new(Float64Array::from(
                (0..n).map(|i| 0.2 * i as f64 + 0.1).collect::<Vec<_>>(),
            )),
        ),
        (
            "status_sequence",
            Arc::new(StringArray::from(vec!["HEEL>CLEAR"; n])),
        ),
        ("pitch_history_deg", Arc::new(b.finish())),
    ];
    let batch = RecordBatch::try_from_iter(cols).unwrap();
    let d = temp("fixed");
    let f = std::fs::File::create(d.join("part-0.parquet")).unwrap();
    let mut w = parquet::arrow::ArrowWriter::try_new(f, batch.schema(), None).unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
    let ds = load_campaign(&d, None).unwrap();
    assert_eq!(ds.len(), n);
    assert_eq!(ds.pitch_points(), p);
    // Rows were written in descending run id: the reader orders them, values travel along.
    assert_eq!(ds.run_ids[0], 0);
    assert_eq!(ds.pitch_deg[0], [110.0, 111.0, 112.0, 113.0, 114.0]);
    assert_eq!(ds.traction_ratio[0], 0.2 * 11.0 + 0.1);
}
