//! The two networks, their training on a campaign, their evaluation and the saved model file.
//!
//! - Recogniser: pitch history -> (traction-ratio class, status-sequence class).
//! - Surrogate: scenario inputs -> (pitch history, status-sequence class).
//!
//! Both are small ReLU perceptrons (`super::mlp`). Features and targets are standardised with
//! statistics of the training rows only, held in f32 as the networks compute in f32; the model
//! file keeps every number the predictions use, so a loaded model predicts bit for bit what
//! the trained one did.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::data::{scenario_path_of_column, Dataset, Split};
use super::frechet::discrete_frechet_1d;
use super::mlp::{self, Heads, Mlp, MlpWeights, Schedule, Targets, TrainingLog};
use super::spec::{column_of_path, SurrogateSpec};
use crate::error::Error;
use crate::error::InputError;

pub const MODEL_FORMAT: &str = "airdrop-surrogate";
pub const MODEL_VERSION: u32 = 1;

/// Everything a trained model is: saved as one JSON file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct SurrogateModel {
    pub format: String,
    pub version: u32,
    pub engine_version: String,
    pub spec: SurrogateSpec,
    /// Hash of the training rows (`Dataset::fingerprint`).
    pub data_fingerprint: String,
    pub trained_on: String,
    pub rows: usize,
    pub rows_train: usize,
    pub rows_validation: usize,
    pub rows_test: usize,
    /// Input columns (dotted paths with `.` replaced by `_`).
    pub input_names: Vec<String>,
    /// The same inputs as dotted scenario paths (what `predict --set` takes and shows).
    pub input_paths: Vec<String>,
    pub input_mean: Vec<f64>,
    pub input_std: Vec<f64>,
    /// Training ranges (training rows), for the out-of-range warning.
    pub input_min: Vec<f64>,
    pub input_max: Vec<f64>,
    /// Used for an input that `predict` is not given.
    pub input_median: Vec<f64>,
    pub pitch_points: usize,
    pub pitch_mean_deg: f64,
    pub pitch_std_deg: f64,
    /// Status-sequence classes, most frequent first.
    pub sequence_classes: Vec<String>,
    /// Recogniser: pitch history -> traction-ratio class.
    pub recogniser_k: Net,
    /// Recogniser: pitch history -> status-sequence class.
    pub recogniser_sequence: Net,
    /// Surrogate: inputs -> pitch history.
    pub surrogate_pitch: Net,
    /// Surrogate: inputs -> status-sequence class.
    pub surrogate_sequence: Net,
}

/// One trained perceptron. Each target has its own network and its own early stopping: a
/// shared stop would end at the epoch where the first (usually a classification head on few
/// validation runs) starts to overfit, long before the pitch regression has converged.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Net {
    pub weights: MlpWeights,
    pub training: TrainingLog,
}

fn f32v(x: f64) -> f64 {
    x as f32 as f64
}

fn median(v: &[f64]) -> f64 {
    percentile(v, 0.5)
}

/// Percentile `q` in [0, 1] by linear interpolation between order statistics (the common
/// "type 7" definition: q = 0.5 is the usual median). NaN for an empty slice.
pub fn percentile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let h = q * (s.len() - 1) as f64;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    s[lo] + (h - lo as f64) * (s[hi] - s[lo])
}

/// Class and its softmax probability, per row, of a single-head classifier.
fn classify(net: &Net, rows: &[Vec<f32>]) -> Result<Vec<(usize, f64)>, Error> {
    let out = Mlp::from_weights(&net.weights)?.predict(rows)?;
    let heads = SurrogateModel::class_heads(out.first().map_or(0, Vec::len));
    Ok(mlp::argmax_heads(&out, &heads)
        .into_iter()
        .zip(&out)
        .map(|(c, row)| (c[0], mlp::softmax_head(row, &heads, 0)[c[0]]))
        .collect())
}

impl SurrogateModel {
    fn class_heads(n: usize) -> Heads {
        Heads {
            regression: 0,
            classes: vec![n],
        }
    }
    fn pitch_heads(&self) -> Heads {
        Heads {
            regression: self.pitch_points,
            classes: vec![],
        }
    }

    fn pitch_features(&self, pitch: &[f64]) -> Vec<f32> {
        let (m, s) = (self.pitch_mean_deg as f32, self.pitch_std_deg as f32);
        pitch.iter().map(|&p| (p as f32 - m) / s).collect()
    }

    fn input_features(&self, x: &[f64]) -> Vec<f32> {
        x.iter()
            .zip(self.input_mean.iter().zip(&self.input_std))
            .map(|(&v, (&m, &s))| (v as f32 - m as f32) / s as f32)
            .collect()
    }

    fn sequence_index(&self, s: &str) -> Option<usize> {
        self.sequence_classes.iter().position(|c| c == s)
    }

    /// Recogniser on pitch histories: (K class, sequence class) per row.
    pub fn recognise(&self, pitch: &[Vec<f64>]) -> Result<Vec<(usize, usize)>, Error> {
        let rows: Vec<Vec<f32>> = pitch.iter().map(|p| self.pitch_features(p)).collect();
        let k = classify(&self.recogniser_k, &rows)?;
        let s = classify(&self.recogniser_sequence, &rows)?;
        Ok(k.into_iter().zip(s).map(|(k, s)| (k.0, s.0)).collect())
    }

    /// Surrogate on input rows: (pitch history in degrees, sequence class, its probability).
    pub fn emulate(&self, inputs: &[Vec<f64>]) -> Result<Vec<(Vec<f64>, usize, f64)>, Error> {
        let rows: Vec<Vec<f32>> = inputs.iter().map(|x| self.input_features(x)).collect();
        let pitch = Mlp::from_weights(&self.surrogate_pitch.weights)?.predict(&rows)?;
        let seq = classify(&self.surrogate_sequence, &rows)?;
        let (m, s) = (self.pitch_mean_deg as f32, self.pitch_std_deg as f32);
        Ok(pitch
            .iter()
            .zip(seq)
            .map(|(row, (c, p))| {
                let pitch = row.iter().map(|&z| (z * s + m) as f64).collect();
                (pitch, c, p)
            })
            .collect())
    }

    /// Write the model as JSON, atomically (temporary file, then rename).
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::json("serialising the model", e))?;
        let tmp = crate::output::table::tmp_path(path);
        let r = std::fs::write(&tmp, text).and_then(|_| std::fs::rename(&tmp, path));
        if r.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        r.map_err(|e| Error::io("writing", path, e))
    }

    pub fn load(path: &Path) -> Result<SurrogateModel, Error> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            Error::Input(InputError::new(
                "MODEL",
                &shown,
                format!("cannot be read: {e}"),
            ))
        })?;
        let m: SurrogateModel = serde_json::from_str(&text).map_err(|e| {
            Error::Input(InputError::new(
                "MODEL",
                &shown,
                format!("is not a surrogate model file: {e}"),
            ))
        })?;
        if m.format != MODEL_FORMAT || m.version != MODEL_VERSION {
            return Err(Error::Input(InputError::new(
                "MODEL",
                &shown,
                format!(
                    "is {} version {}, this engine reads {MODEL_FORMAT} version {MODEL_VERSION}",
                    m.format, m.version
                ),
            )));
        }
        Ok(m)
    }
}

/// Status-sequence classes of a dataset: most frequent first, ties by name.
fn sequence_vocabulary(ds: &Dataset) -> Vec<String> {
    let mut count: BTreeMap<&str, usize> = BTreeMap::new();
    for s in &ds.status_sequence {
        *count.entry(s).or_default() += 1;
    }
    let mut v: Vec<(&str, usize)> = count.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    v.into_iter().map(|(s, _)| s.to_string()).collect()
}

fn pick<T: Clone>(v: &[T], idx: &[usize]) -> Vec<T> {
    idx.iter().map(|&i| v[i].clone()).collect()
}

/// Train both networks on `ds` with the seed of its spec.
pub fn train_models(ds: &Dataset) -> Result<SurrogateModel, Error> {
    let spec = &ds.spec;
    // A recogniser of one class learns nothing: refuse rather than report its accuracy.
    let mut classes: Vec<usize> = ds.traction_ratio.iter().map(|&k| spec.k_class(k)).collect();
    classes.sort_unstable();
    classes.dedup();
    if classes.len() < 2 {
        return Err(Error::Input(crate::error::InputError::new(
            "surrogate.traction_ratio_bins",
            format!("{:?}", spec.traction_ratio_bins),
            format!(
                "every ok run of {} falls in one traction-ratio class ({}): the recogniser needs \
                 runs in at least two (disperse {} across the bins, or choose the bins)",
                ds.dir.display(),
                classes
                    .first()
                    .map_or("none".to_string(), |&c| spec.k_class_label(c)),
                spec.traction_ratio_input
            ),
        )));
    }
    let split = ds.split(spec.seed);
    let tr = &split.train;
    let p = ds.pitch_points();
    let n_in = ds.input_names.len();

    // Standardisation from the training rows only.
    let all_pitch: Vec<f64> = tr.iter().flat_map(|&i| ds.pitch_deg[i].clone()).collect();
    let pm = all_pitch.iter().sum::<f64>() / all_pitch.len() as f64;
    let ps =
        (all_pitch.iter().map(|v| (v - pm).powi(2)).sum::<f64>() / all_pitch.len() as f64).sqrt();
    let ps = if ps > 1e-9 { ps } else { 1.0 };
    let col = |j: usize| -> Vec<f64> { tr.iter().map(|&i| ds.inputs[i][j]).collect() };
    let mut input_mean = Vec::new();
    let mut input_std = Vec::new();
    let mut input_min = Vec::new();
    let mut input_max = Vec::new();
    let mut input_median = Vec::new();
    for j in 0..n_in {
        let c = col(j);
        let m = c.iter().sum::<f64>() / c.len() as f64;
        let s = (c.iter().map(|v| (v - m).powi(2)).sum::<f64>() / c.len() as f64).sqrt();
        // A constant input carries nothing; scale 1 keeps it harmless.
        let s = if s > 1e-12 * m.abs().max(1.0) { s } else { 1.0 };
        input_mean.push(f32v(m));
        input_std.push(f32v(s));
        input_min.push(c.iter().copied().fold(f64::INFINITY, f64::min));
        input_max.push(c.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        input_median.push(median(&c));
    }

    let mut model = SurrogateModel {
        format: MODEL_FORMAT.into(),
        version: MODEL_VERSION,
        engine_version: env!("CARGO_PKG_VERSION").into(),
        spec: spec.clone(),
        data_fingerprint: ds.fingerprint(),
        trained_on: ds.dir.display().to_string(),
        rows: ds.len(),
        rows_train: split.train.len(),
        rows_validation: split.validation.len(),
        rows_test: split.test.len(),
        input_names: ds.input_names.clone(),
        input_paths: match &spec.inputs {
            Some(paths) => paths.clone(),
            None => ds
                .input_names
                .iter()
                .map(|n| scenario_path_of_column(n).unwrap_or_else(|| n.clone()))
                .collect(),
        },
        input_mean,
        input_std,
        input_min,
        input_max,
        input_median,
        pitch_points: p,
        pitch_mean_deg: f32v(pm),
        pitch_std_deg: f32v(ps),
        sequence_classes: sequence_vocabulary(ds),
        recogniser_k: empty_net(),
        recogniser_sequence: empty_net(),
        surrogate_pitch: empty_net(),
        surrogate_sequence: empty_net(),
    };

    let k_class: Vec<usize> = ds.traction_ratio.iter().map(|&k| spec.k_class(k)).collect();
    let seq_class: Vec<usize> = ds
        .status_sequence
        .iter()
        .map(|s| {
            model
                .sequence_index(s)
                .expect("vocabulary covers the dataset")
        })
        .collect();
    let pitch_rows: Vec<Vec<f32>> = ds
        .pitch_deg
        .iter()
        .map(|r| model.pitch_features(r))
        .collect();
    let input_rows: Vec<Vec<f32>> = ds.inputs.iter().map(|r| model.input_features(r)).collect();

    let n_seq = model.sequence_classes.len();
    let fit = |features: &[Vec<f32>],
               heads: Heads,
               targets: &dyn Fn(&[usize]) -> Result<Targets, Error>,
               salt: u64|
     -> Result<Net, Error> {
        let mut sizes = vec![features[0].len()];
        sizes.extend(&spec.hidden_layers);
        sizes.push(heads.width());
        let xt = mlp::matrix(&pick(features, &split.train))?;
        let xv = mlp::matrix(&pick(features, &split.validation))?;
        let net = Mlp::init(&sizes, spec.seed ^ salt)?;
        let (net, training) = mlp::train(
            net,
            &heads,
            (&xt, &targets(&split.train)?),
            (&xv, &targets(&split.validation)?),
            Schedule {
                learning_rate: spec.learning_rate,
                max_epochs: spec.max_epochs,
                patience: spec.patience_epochs,
            },
        )?;
        Ok(Net {
            weights: net.weights()?,
            training,
        })
    };
    // Distinct initialisation streams per network (salts are arbitrary constants).
    model.recogniser_k = fit(
        &pitch_rows,
        SurrogateModel::class_heads(spec.k_classes()),
        &|idx| Targets::new(None, &[&pick(&k_class, idx)]),
        0x5245_434b,
    )?;
    model.recogniser_sequence = fit(
        &pitch_rows,
        SurrogateModel::class_heads(n_seq),
        &|idx| Targets::new(None, &[&pick(&seq_class, idx)]),
        0x5245_4353,
    )?;
    model.surrogate_pitch = fit(
        &input_rows,
        model.pitch_heads(),
        &|idx| Targets::new(Some(&pick(&pitch_rows, idx)), &[]),
        0x5355_5250,
    )?;
    model.surrogate_sequence = fit(
        &input_rows,
        SurrogateModel::class_heads(n_seq),
        &|idx| Targets::new(None, &[&pick(&seq_class, idx)]),
        0x5355_5253,
    )?;
    Ok(model)
}

fn empty_net() -> Net {
    Net {
        weights: MlpWeights { layers: vec![] },
        training: empty_log(),
    }
}

fn empty_log() -> TrainingLog {
    TrainingLog {
        epochs_run: 0,
        best_epoch: 0,
        best_validation_loss: f64::NAN,
        final_training_loss: f64::NAN,
        stopped_early: false,
    }
}

/// A confusion matrix: `counts[true][predicted]`.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct Confusion {
    pub labels: Vec<String>,
    pub counts: Vec<Vec<usize>>,
}

impl Confusion {
    fn new(labels: Vec<String>, truth: &[usize], pred: &[usize]) -> Confusion {
        let n = labels.len();
        let mut counts = vec![vec![0; n]; n];
        for (&t, &p) in truth.iter().zip(pred) {
            counts[t][p] += 1;
        }
        Confusion { labels, counts }
    }
    pub fn accuracy(&self) -> f64 {
        let total: usize = self.counts.iter().flatten().sum();
        let right: usize = (0..self.labels.len()).map(|i| self.counts[i][i]).sum();
        right as f64 / total.max(1) as f64
    }
    /// Aligned text rendering (rows: simulated, columns: predicted).
    pub fn to_text(&self) -> String {
        let w = self
            .labels
            .iter()
            .map(String::len)
            .max()
            .unwrap_or(4)
            .max(6);
        let mut s = format!("{:>w$} | predicted\n", "true");
        for (i, row) in self.counts.iter().enumerate() {
            s.push_str(&format!("{:>w$} |", self.labels[i]));
            for c in row {
                s.push_str(&format!(" {c:>4}"));
            }
            s.push('\n');
        }
        s.push_str(&format!("{:>w$} |", "col #"));
        for j in 0..self.labels.len() {
            s.push_str(&format!(" {:>4}", j));
        }
        s.push('\n');
        s
    }
}

/// Scores on one part of the split.
#[derive(Serialize, Clone, Debug)]
pub struct SplitScores {
    pub name: String,
    pub rows: usize,
    /// Recogniser: traction-ratio class.
    pub recogniser_k: Confusion,
    pub recogniser_k_accuracy: f64,
    /// Recogniser: status-sequence class.
    pub recogniser_sequence: Confusion,
    pub recogniser_sequence_accuracy: f64,
    /// Surrogate: discrete Fréchet distance of each row's predicted vs simulated pitch history.
    pub frechet_deg: Vec<f64>,
    pub frechet_median_deg: f64,
    pub frechet_p90_deg: f64,
    pub frechet_max_deg: f64,
    /// Surrogate: largest pointwise |predicted - simulated| per row, median over rows (a timing
    /// error shows here, the Fréchet distance forgives it).
    pub pointwise_max_error_median_deg: f64,
    pub status_sequence_accuracy: f64,
}

/// The evaluation of a model on a campaign.
#[derive(Serialize, Clone, Debug)]
pub struct Evaluation {
    /// The campaign is the one the model was trained on (same fingerprint).
    pub same_data: bool,
    pub train: SplitScores,
    pub validation: SplitScores,
    pub test: SplitScores,
    /// Test accuracy of always answering the training set's most frequent K class.
    pub majority_baseline_accuracy: f64,
    pub majority_class: String,
    /// Same baseline for the status sequence (most frequent training sequence).
    pub sequence_majority_baseline_accuracy: f64,
    pub median_peak_pitch_deg: f64,
}

/// Evaluate `model` on `ds`, split with the model's seed.
pub fn evaluate(model: &SurrogateModel, ds: &Dataset) -> Result<Evaluation, Error> {
    if ds.pitch_points() != model.pitch_points {
        return Err(Error::Input(InputError::new(
            "DIR",
            ds.dir.display(),
            format!(
                "has pitch histories of {} points, the model was trained on {}",
                ds.pitch_points(),
                model.pitch_points
            ),
        )));
    }
    // Inputs in the model's order.
    let mut cols = Vec::new();
    for n in &model.input_names {
        let j = ds.input_names.iter().position(|c| c == n).ok_or_else(|| {
            Error::Input(InputError::new(
                "DIR",
                ds.dir.display(),
                format!("has no input column {n}, which the model needs"),
            ))
        })?;
        cols.push(j);
    }
    let inputs: Vec<Vec<f64>> = ds
        .inputs
        .iter()
        .map(|r| cols.iter().map(|&j| r[j]).collect())
        .collect();
    let split: Split = ds.split(model.spec.seed);
    let k_labels: Vec<String> = (0..model.spec.k_classes())
        .map(|c| model.spec.k_class_label(c))
        .collect();
    let mut seq_labels = model.sequence_classes.clone();
    let unseen = seq_labels.len();
    let seq_truth: Vec<usize> = ds
        .status_sequence
        .iter()
        .map(|s| model.sequence_index(s).unwrap_or(unseen))
        .collect();
    if seq_truth.contains(&unseen) {
        seq_labels.push("(unseen)".into());
    }
    let k_truth: Vec<usize> = ds
        .traction_ratio
        .iter()
        .map(|&k| model.spec.k_class(k))
        .collect();
    let recognised = model.recognise(&ds.pitch_deg)?;
    let emulated = model.emulate(&inputs)?;

    let scores = |name: &str, idx: &[usize]| -> SplitScores {
        let kt = pick(&k_truth, idx);
        let kp: Vec<usize> = idx.iter().map(|&i| recognised[i].0).collect();
        let st = pick(&seq_truth, idx);
        let sp: Vec<usize> = idx.iter().map(|&i| recognised[i].1).collect();
        let ck = Confusion::new(k_labels.clone(), &kt, &kp);
        let cs = Confusion::new(seq_labels.clone(), &st, &sp);
        let frechet: Vec<f64> = idx
            .iter()
            .map(|&i| discrete_frechet_1d(&emulated[i].0, &ds.pitch_deg[i]).expect("P >= 2 points"))
            .collect();
        let pointwise: Vec<f64> = idx
            .iter()
            .map(|&i| {
                emulated[i]
                    .0
                    .iter()
                    .zip(&ds.pitch_deg[i])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .collect();
        let seq_right = idx
            .iter()
            .filter(|&&i| emulated[i].1 == seq_truth[i])
            .count();
        SplitScores {
            name: name.into(),
            rows: idx.len(),
            recogniser_k_accuracy: ck.accuracy(),
            recogniser_k: ck,
            recogniser_sequence_accuracy: cs.accuracy(),
            recogniser_sequence: cs,
            frechet_median_deg: percentile(&frechet, 0.5),
            frechet_p90_deg: percentile(&frechet, 0.9),
            frechet_max_deg: frechet.iter().copied().fold(f64::NAN, f64::max),
            frechet_deg: frechet,
            pointwise_max_error_median_deg: percentile(&pointwise, 0.5),
            status_sequence_accuracy: seq_right as f64 / idx.len().max(1) as f64,
        }
    };

    // Baselines from the training rows' most frequent classes.
    let majority = |truth: &[usize], n: usize| -> usize {
        let mut count = vec![0usize; n];
        for &i in &split.train {
            count[truth[i]] += 1;
        }
        // First of the most frequent classes: deterministic.
        (0..n).fold(0, |b, c| if count[c] > count[b] { c } else { b })
    };
    let mk = majority(&k_truth, k_labels.len());
    let ms = majority(&seq_truth, seq_labels.len());
    let test = &split.test;
    let base = test.iter().filter(|&&i| k_truth[i] == mk).count() as f64 / test.len() as f64;
    let seq_base = test.iter().filter(|&&i| seq_truth[i] == ms).count() as f64 / test.len() as f64;
    let peaks: Vec<f64> = test
        .iter()
        .map(|&i| ds.pitch_deg[i].iter().fold(0.0_f64, |a, &b| a.max(b.abs())))
        .collect();
    Ok(Evaluation {
        same_data: ds.fingerprint() == model.data_fingerprint,
        train: scores("train", &split.train),
        validation: scores("validation", &split.validation),
        test: scores("test", test),
        majority_baseline_accuracy: base,
        majority_class: k_labels[mk].clone(),
        sequence_majority_baseline_accuracy: seq_base,
        median_peak_pitch_deg: percentile(&peaks, 0.5),
    })
}

impl Evaluation {
    /// The `eval --json` object.
    pub fn to_json(&self) -> serde_json::Value {
        let mut j = serde_json::json!({
            "recogniser_test_accuracy": self.test.recogniser_k_accuracy,
            "majority_baseline_accuracy": self.majority_baseline_accuracy,
            "frechet_median_deg": self.test.frechet_median_deg,
            "frechet_p90_deg": self.test.frechet_p90_deg,
            "frechet_max_deg": self.test.frechet_max_deg,
            "status_sequence_accuracy": self.test.status_sequence_accuracy,
            "recogniser_sequence_test_accuracy": self.test.recogniser_sequence_accuracy,
            "sequence_majority_baseline_accuracy": self.sequence_majority_baseline_accuracy,
            "pointwise_max_error_median_deg": self.test.pointwise_max_error_median_deg,
            "median_peak_pitch_deg": self.median_peak_pitch_deg,
            "majority_class": self.majority_class,
            "same_data": self.same_data,
        });
        let splits: serde_json::Value = [&self.train, &self.validation, &self.test]
            .iter()
            .map(|s| {
                (
                    s.name.clone(),
                    serde_json::to_value(s).expect("scores serialise"),
                )
            })
            .collect::<serde_json::Map<_, _>>()
            .into();
        j["splits"] = splits;
        j
    }

    /// The `eval` text report.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        if !self.same_data {
            s.push_str(
                "note: this campaign is not the one the model was trained on; the split is \
                 recomputed over it with the model's seed\n\n",
            );
        }
        s.push_str("Recogniser: pitch history -> traction-ratio class\n");
        for p in [&self.train, &self.validation, &self.test] {
            s.push_str(&format!(
                "\n{} ({} runs): accuracy {:.3}\n{}",
                p.name,
                p.rows,
                p.recogniser_k_accuracy,
                p.recogniser_k.to_text()
            ));
        }
        s.push_str(&format!(
            "\nmajority-class baseline on test ({}): {:.3}\n",
            self.majority_class, self.majority_baseline_accuracy
        ));
        s.push_str("\nRecogniser: pitch history -> status-sequence class\n");
        for (i, l) in self.test.recogniser_sequence.labels.iter().enumerate() {
            s.push_str(&format!("  {i:>2}: {l}\n"));
        }
        for p in [&self.train, &self.validation, &self.test] {
            s.push_str(&format!(
                "\n{} ({} runs): accuracy {:.3}\n{}",
                p.name,
                p.rows,
                p.recogniser_sequence_accuracy,
                p.recogniser_sequence.to_text()
            ));
        }
        s.push_str(&format!(
            "\nmajority-sequence baseline on test: {:.3}\n",
            self.sequence_majority_baseline_accuracy
        ));
        s.push_str("\nSurrogate: inputs -> pitch history and status sequence\n");
        s.push_str(&format!(
            "{:<11} {:>5} {:>17} {:>14} {:>14} {:>22} {:>16}\n",
            "part",
            "runs",
            "frechet median",
            "frechet p90",
            "frechet max",
            "pointwise max (median)",
            "sequence acc."
        ));
        for p in [&self.train, &self.validation, &self.test] {
            s.push_str(&format!(
                "{:<11} {:>5} {:>13.3} deg {:>10.3} deg {:>10.3} deg {:>18.3} deg {:>16.3}\n",
                p.name,
                p.rows,
                p.frechet_median_deg,
                p.frechet_p90_deg,
                p.frechet_max_deg,
                p.pointwise_max_error_median_deg,
                p.status_sequence_accuracy
            ));
        }
        s.push_str(&format!(
            "median peak |pitch| of the test runs: {:.3} deg\n",
            self.median_peak_pitch_deg
        ));
        s
    }
}

/// One input the prediction lies outside the training range of.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct OutOfRange {
    pub input: String,
    pub value: f64,
    pub min: f64,
    pub max: f64,
}

/// What `predict` returns.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct Prediction {
    /// The inputs used, in the model's order (dotted paths).
    pub inputs: Vec<(String, f64)>,
    /// Inputs not given, set to their training median.
    pub defaulted: Vec<String>,
    pub outside_training_range: Vec<OutOfRange>,
    pub pitch_history_deg: Vec<f64>,
    pub status_sequence: String,
    pub status_sequence_probability: f64,
}

/// Predict from `--set PATH=VALUE` assignments (dotted paths or column names).
pub fn predict(model: &SurrogateModel, assignments: &[(String, f64)]) -> Result<Prediction, Error> {
    let mut x = model.input_median.clone();
    let mut given = vec![false; x.len()];
    for (path, value) in assignments {
        let c = column_of_path(path);
        let j = model
            .input_names
            .iter()
            .position(|n| *n == c || *n == *path)
            .ok_or_else(|| {
                Error::Input(InputError::new(
                    path,
                    value,
                    format!(
                        "is not an input of this surrogate (its inputs: {})",
                        model.input_paths.join(", ")
                    ),
                ))
            })?;
        if !value.is_finite() {
            return Err(Error::Input(InputError::new(
                path,
                value,
                "must be a finite number",
            )));
        }
        x[j] = *value;
        given[j] = true;
    }
    let out = model.emulate(std::slice::from_ref(&x))?.remove(0);
    let outside = x
        .iter()
        .enumerate()
        .filter(|&(j, &v)| v < model.input_min[j] || v > model.input_max[j])
        .map(|(j, &v)| OutOfRange {
            input: model.input_paths[j].clone(),
            value: v,
            min: model.input_min[j],
            max: model.input_max[j],
        })
        .collect();
    Ok(Prediction {
        inputs: model.input_paths.iter().cloned().zip(x).collect(),
        defaulted: model
            .input_paths
            .iter()
            .zip(&given)
            .filter(|(_, g)| !**g)
            .map(|(n, _)| n.clone())
            .collect(),
        outside_training_range: outside,
        pitch_history_deg: out.0,
        status_sequence: model.sequence_classes[out.1].clone(),
        status_sequence_probability: out.2,
    })
}

impl Prediction {
    /// Summary of the predicted pitch history: (peak |pitch|, its tau), min, max, end value.
    pub fn pitch_summary(&self) -> PitchSummary {
        let p = &self.pitch_history_deg;
        let tau = |i: usize| i as f64 / (p.len() - 1) as f64;
        let (imax, imin, ipk) = (0..p.len()).fold((0, 0, 0), |(a, b, c), i| {
            (
                if p[i] > p[a] { i } else { a },
                if p[i] < p[b] { i } else { b },
                if p[i].abs() > p[c].abs() { i } else { c },
            )
        });
        PitchSummary {
            max_deg: p[imax],
            max_tau: tau(imax),
            min_deg: p[imin],
            min_tau: tau(imin),
            peak_abs_deg: p[ipk].abs(),
            peak_tau: tau(ipk),
            start_deg: p[0],
            end_deg: p[p.len() - 1],
        }
    }

    pub fn to_json(&self) -> serde_json::Value {
        let mut j = serde_json::to_value(self).expect("a prediction serialises");
        j["inputs"] = self
            .inputs
            .iter()
            .map(|(n, v)| (n.clone(), serde_json::json!(v)))
            .collect::<serde_json::Map<_, _>>()
            .into();
        j["pitch_summary"] = serde_json::to_value(self.pitch_summary()).expect("serialises");
        j
    }

    pub fn to_text(&self) -> String {
        let mut s = String::new();
        for o in &self.outside_training_range {
            s.push_str(&format!(
                "warning: {} = {} lies outside the training range [{}, {}]: the surrogate \
                 extrapolates\n",
                o.input, o.value, o.min, o.max
            ));
        }
        s.push_str("inputs:\n");
        for (n, v) in &self.inputs {
            let note = if self.defaulted.contains(n) {
                "  (not given: training median)"
            } else {
                ""
            };
            s.push_str(&format!("  {n:<28} {v}{note}\n"));
        }
        let ps = self.pitch_summary();
        s.push_str(&format!(
            "predicted pitch history ({} points over tau = t / t_end in [0, 1]):\n",
            self.pitch_history_deg.len()
        ));
        s.push_str(&format!(
            "  peak |pitch| {:.2} deg at tau {:.3}\n  max {:.2} deg at tau {:.3}\n  min {:.2} deg at tau {:.3}\n  start {:.2} deg, end {:.2} deg\n",
            ps.peak_abs_deg, ps.peak_tau, ps.max_deg, ps.max_tau, ps.min_deg, ps.min_tau, ps.start_deg, ps.end_deg
        ));
        s.push_str(&format!(
            "predicted status sequence: {} (probability {:.3})\n",
            self.status_sequence, self.status_sequence_probability
        ));
        s
    }
}

/// Summary numbers of a pitch history.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct PitchSummary {
    pub peak_abs_deg: f64,
    pub peak_tau: f64,
    pub max_deg: f64,
    pub max_tau: f64,
    pub min_deg: f64,
    pub min_tau: f64,
    pub start_deg: f64,
    pub end_deg: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        assert_eq!(percentile(&[4.0, 1.0, 3.0, 2.0], 0.5), 2.5);
        assert_eq!(percentile(&[5.0, 1.0, 3.0], 0.5), 3.0);
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        // h = 0.9 * 9 = 8.1: 9 + 0.1 * (10 - 9).
        assert!((percentile(&v, 0.9) - 9.1).abs() < 1e-12);
        assert_eq!(percentile(&v, 1.0), 10.0);
        assert!(percentile(&[], 0.5).is_nan());
    }

    #[test]
    fn confusion_counts_truth_by_prediction() {
        let c = Confusion::new(
            vec!["a".into(), "b".into(), "c".into()],
            &[0, 0, 1, 2, 2, 2],
            &[0, 1, 1, 2, 0, 2],
        );
        assert_eq!(c.counts, vec![vec![1, 1, 0], vec![0, 1, 0], vec![1, 0, 2]]);
        assert!((c.accuracy() - 4.0 / 6.0).abs() < 1e-15);
    }
}
