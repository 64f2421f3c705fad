//! `airdrop surrogate` through the binary: train, eval (text and --json), predict, and the
//! refusals (exit code 2, the input named, nothing written).

use std::path::PathBuf;
use std::process::{Command, Output};

fn airdrop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_airdrop"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "airdrop-surrogate-cli-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(args: &[&str]) -> (String, String) {
    let o = airdrop(args);
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(0), "args {args:?}: {err}");
    (out, err)
}

fn refused(args: &[&str], needles: &[&str]) {
    let o = airdrop(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "args {args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "args {args:?}: stderr lacks {n:?}: {err}");
    }
}

#[test]
fn train_eval_predict_round_trip() {
    let d = temp_dir("flow");
    let camp = d.join("camp");
    let model = d.join("model.json");
    let (c, m) = (camp.to_str().unwrap(), model.to_str().unwrap());
    ok(&["surrogate", "synthetic", c]);
    let (out, _) = ok(&["surrogate", "train", c, "--out", m]);
    assert!(out.contains("120 ok runs of 130"), "{out}");
    assert!(out.contains("84 train, 24 validation, 12 test"), "{out}");
    assert!(model.is_file());

    // Text report: the three confusion matrices and the Fréchet table.
    let (out, _) = ok(&["surrogate", "eval", m, c]);
    for needle in [
        "train (84 runs)",
        "validation (24 runs)",
        "test (12 runs)",
        "majority-class baseline",
        "frechet median",
    ] {
        assert!(out.contains(needle), "eval lacks {needle:?}:\n{out}");
    }
    assert!(
        !out.contains("not the one the model was trained on"),
        "{out}"
    );

    // JSON: one object with the documented keys, each a number in its range.
    let (out, _) = ok(&["surrogate", "eval", m, c, "--json"]);
    let j: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    for k in [
        "recogniser_test_accuracy",
        "majority_baseline_accuracy",
        "status_sequence_accuracy",
    ] {
        let v = j[k].as_f64().unwrap_or_else(|| panic!("{k} missing: {j}"));
        assert!((0.0..=1.0).contains(&v), "{k} = {v}");
    }
    for k in ["frechet_median_deg", "frechet_p90_deg"] {
        let v = j[k].as_f64().unwrap_or_else(|| panic!("{k} missing: {j}"));
        assert!(v >= 0.0 && v.is_finite(), "{k} = {v}");
    }
    assert!(j["frechet_p90_deg"].as_f64() >= j["frechet_median_deg"].as_f64());
    assert_eq!(j["splits"]["test"]["rows"], 12);

    // Predict inside and outside the training ranges.
    let (out, err) = ok(&[
        "surrogate",
        "predict",
        m,
        "--set",
        "extraction.traction_ratio=0.2",
    ]);
    assert!(out.contains("predicted status sequence"), "{out}");
    assert!(out.contains("peak |pitch|"), "{out}");
    assert!(!out.contains("outside the training range"), "{out}{err}");
    let (out, _) = ok(&[
        "surrogate",
        "predict",
        m,
        "--set",
        "extraction.traction_ratio=9",
        "--set",
        "bay.friction=0.1",
    ]);
    assert!(
        out.contains("warning: extraction.traction_ratio = 9 lies outside the training range"),
        "{out}"
    );
    let (out, err) = ok(&[
        "surrogate",
        "predict",
        m,
        "--json",
        "--set",
        "extraction.traction_ratio=9",
    ]);
    let j: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    assert_eq!(j["pitch_history_deg"].as_array().unwrap().len(), 64);
    assert_eq!(
        j["outside_training_range"][0]["input"],
        "extraction.traction_ratio"
    );
    assert!(j["status_sequence"].is_string());
    assert!(err.contains("outside the training range"), "{err}");

    // Another campaign: eval says the split is not the training split.
    let other = d.join("other");
    ok(&[
        "surrogate",
        "synthetic",
        other.to_str().unwrap(),
        "--seed",
        "99",
    ]);
    let (out, _) = ok(&["surrogate", "eval", m, other.to_str().unwrap()]);
    assert!(
        out.contains("not the one the model was trained on"),
        "{out}"
    );

    // Refusals name the input.
    refused(
        &["surrogate", "predict", m, "--set", "bay.frictoin=0.1"],
        &["bay.frictoin", "not an input of this surrogate"],
    );
    refused(
        &["surrogate", "predict", m, "--set", "bay.friction=lots"],
        &["bay.friction", "lots", "must be a number"],
    );
    refused(
        &["surrogate", "predict", c, "--set", "bay.friction=0.1"],
        &["MODEL"],
    );
    refused(
        &["surrogate", "eval", m, d.to_str().unwrap()],
        &["no *.parquet"],
    );
}

#[test]
fn bad_train_inputs_write_nothing() {
    let d = temp_dir("bad");
    let model = d.join("model.json");
    let m = model.to_str().unwrap();
    refused(
        &[
            "surrogate",
            "train",
            d.join("nosuch").to_str().unwrap(),
            "--out",
            m,
        ],
        &["DIR", "readable campaign directory"],
    );
    refused(
        &["surrogate", "train", d.to_str().unwrap(), "--out", m],
        &["no *.parquet"],
    );
    let camp = d.join("camp");
    ok(&[
        "surrogate",
        "synthetic",
        camp.to_str().unwrap(),
        "--runs",
        "20",
    ]);
    refused(
        &[
            "surrogate",
            "train",
            camp.to_str().unwrap(),
            "--out",
            d.join("nodir/model.json").to_str().unwrap(),
        ],
        &["--out", "directory must exist"],
    );
    assert!(!model.exists());
    assert!(!d.join("nodir").exists());
}

#[test]
fn the_model_file_depends_on_the_data_and_seed_only() {
    // Same data and seed: the same bytes, whatever the thread count (the project's rule:
    // results depend only on inputs and seed). The networks are small enough that candle's
    // matrix products do not split their sums over threads.
    let d = temp_dir("threads");
    let camp = d.join("camp");
    let c = camp.to_str().unwrap();
    ok(&["surrogate", "synthetic", c]);
    let mut files = Vec::new();
    for threads in ["1", "2", "2"] {
        let f = d.join(format!("m{}.json", files.len()));
        let o = Command::new(env!("CARGO_BIN_EXE_airdrop"))
            .env("RAYON_NUM_THREADS", threads)
            .args(["surrogate", "train", c, "--out", f.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o.stderr));
        files.push(std::fs::read(&f).unwrap());
    }
    assert!(files[1] == files[2], "same thread count, different model");
    assert!(files[0] == files[1], "1 and 2 threads, different model");
    // Another seed is another model.
    let f = d.join("seed7.json");
    ok(&[
        "surrogate",
        "train",
        c,
        "--out",
        f.to_str().unwrap(),
        "--seed",
        "7",
    ]);
    assert!(std::fs::read(&f).unwrap() != files[0]);
}
