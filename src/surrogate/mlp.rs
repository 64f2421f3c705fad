//! Small multilayer perceptrons with ReLU, trained with candle (CPU, f32).
//!
//! Weights are initialised from our own seeded generator (He-uniform), not candle's, so a
//! network depends only on its seed. Training is full-batch Adam with early stopping on the
//! validation loss: every epoch sees the same data in the same order, so for a given seed and
//! thread count the result is bit-reproducible.

use candle_core::{Device, Tensor, Var};
use candle_nn::{Optimizer, ParamsAdamW};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::SurrogateError;

/// One dense layer: `weight` row-major `out_dim x in_dim`. Stored as f64 numbers holding f32
/// values exactly, so a JSON round trip cannot move a weight.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct LayerWeights {
    pub in_dim: usize,
    pub out_dim: usize,
    pub weight: Vec<f64>,
    pub bias: Vec<f64>,
}

/// The weights of a perceptron: ReLU after every layer but the last.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct MlpWeights {
    pub layers: Vec<LayerWeights>,
}

/// How a training ended.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct TrainingLog {
    pub epochs_run: usize,
    /// Epoch (1-based) whose weights were kept.
    pub best_epoch: usize,
    pub best_validation_loss: f64,
    pub final_training_loss: f64,
    pub stopped_early: bool,
}

pub(crate) fn ce(e: candle_core::Error) -> SurrogateError {
    SurrogateError::Io(format!("neural network: {e}"))
}

/// A network held as candle variables.
pub struct Mlp {
    vars: Vec<(Var, Var)>,
}

impl Mlp {
    /// He-uniform weights U(-sqrt(6 / fan_in), +sqrt(6 / fan_in)) (keeps the ReLU activations'
    /// variance from layer to layer), zero biases, from a Xoshiro256++ stream of `seed`.
    pub fn init(sizes: &[usize], seed: u64) -> Result<Mlp, SurrogateError> {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut layers = Vec::new();
        for w in sizes.windows(2) {
            let (fan_in, fan_out) = (w[0], w[1]);
            let a = (6.0 / fan_in as f64).sqrt();
            let weight = (0..fan_in * fan_out)
                .map(|_| (rng.random_range(-a..a) as f32) as f64)
                .collect();
            layers.push(LayerWeights {
                in_dim: fan_in,
                out_dim: fan_out,
                weight,
                bias: vec![0.0; fan_out],
            });
        }
        Mlp::from_weights(&MlpWeights { layers })
    }

    pub fn from_weights(w: &MlpWeights) -> Result<Mlp, SurrogateError> {
        let dev = Device::Cpu;
        let mut vars = Vec::new();
        for l in &w.layers {
            if l.weight.len() != l.in_dim * l.out_dim || l.bias.len() != l.out_dim {
                return Err(SurrogateError::Io(
                    "model file: a layer's weights do not match its size".into(),
                ));
            }
            let wt: Vec<f32> = l.weight.iter().map(|&x| x as f32).collect();
            let bt: Vec<f32> = l.bias.iter().map(|&x| x as f32).collect();
            let wt = Tensor::from_vec(wt, (l.out_dim, l.in_dim), &dev).map_err(ce)?;
            let bt = Tensor::from_vec(bt, l.out_dim, &dev).map_err(ce)?;
            vars.push((
                Var::from_tensor(&wt).map_err(ce)?,
                Var::from_tensor(&bt).map_err(ce)?,
            ));
        }
        Ok(Mlp { vars })
    }

    pub fn weights(&self) -> Result<MlpWeights, SurrogateError> {
        let mut layers = Vec::new();
        for (w, b) in &self.vars {
            let (out_dim, in_dim) = w.as_tensor().dims2().map_err(ce)?;
            let weight = w
                .as_tensor()
                .flatten_all()
                .and_then(|t| t.to_vec1::<f32>())
                .map_err(ce)?
                .into_iter()
                .map(f64::from)
                .collect();
            let bias = b
                .as_tensor()
                .to_vec1::<f32>()
                .map_err(ce)?
                .into_iter()
                .map(f64::from)
                .collect();
            layers.push(LayerWeights {
                in_dim,
                out_dim,
                weight,
                bias,
            });
        }
        Ok(MlpWeights { layers })
    }

    fn all_vars(&self) -> Vec<Var> {
        self.vars
            .iter()
            .flat_map(|(w, b)| [w.clone(), b.clone()])
            .collect()
    }

    /// Forward pass on a `batch x in_dim` tensor.
    pub fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let mut h = x.clone();
        let last = self.vars.len() - 1;
        for (i, (w, b)) in self.vars.iter().enumerate() {
            h = h
                .matmul(&w.as_tensor().t()?)?
                .broadcast_add(b.as_tensor())?;
            if i < last {
                h = h.relu()?;
            }
        }
        Ok(h)
    }

    /// Forward pass on rows of f32 features; returns rows of outputs.
    pub fn predict(&self, rows: &[Vec<f32>]) -> Result<Vec<Vec<f32>>, SurrogateError> {
        let x = matrix(rows)?;
        self.forward(&x)
            .and_then(|y| y.to_vec2::<f32>())
            .map_err(ce)
    }
}

/// A `rows x cols` f32 tensor.
pub fn matrix(rows: &[Vec<f32>]) -> Result<Tensor, SurrogateError> {
    let cols = rows.first().map_or(0, Vec::len);
    let flat: Vec<f32> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    Tensor::from_vec(flat, (rows.len(), cols), &Device::Cpu).map_err(ce)
}

/// Class indices as the u32 tensor candle's cross entropy takes.
pub fn labels(classes: &[usize]) -> Result<Tensor, SurrogateError> {
    let v: Vec<u32> = classes.iter().map(|&c| c as u32).collect();
    Tensor::from_vec(v, classes.len(), &Device::Cpu).map_err(ce)
}

/// What the output vector of a network means: a regression block (mean squared error on
/// standardised targets) followed by classification heads (softmax cross entropy each).
#[derive(Clone, Debug)]
pub struct Heads {
    pub regression: usize,
    pub classes: Vec<usize>,
}

impl Heads {
    pub fn width(&self) -> usize {
        self.regression + self.classes.iter().sum::<usize>()
    }
}

/// Targets of one part of the split, as tensors.
pub struct Targets {
    pub regression: Option<Tensor>,
    pub classes: Vec<Tensor>,
}

impl Targets {
    pub fn new(
        regression: Option<&[Vec<f32>]>,
        classes: &[&[usize]],
    ) -> Result<Targets, SurrogateError> {
        Ok(Targets {
            regression: regression.map(matrix).transpose()?,
            classes: classes
                .iter()
                .map(|c| labels(c))
                .collect::<Result<_, _>>()?,
        })
    }
}

/// The loss: MSE of the regression block plus the cross entropy of each head, unweighted (the
/// targets are standardised, so the terms are of order one each).
pub fn loss(out: &Tensor, heads: &Heads, t: &Targets) -> candle_core::Result<Tensor> {
    let mut total: Option<Tensor> = None;
    let mut add = |x: Tensor| -> candle_core::Result<()> {
        total = Some(match total.take() {
            None => x,
            Some(t) => (t + x)?,
        });
        Ok(())
    };
    if let Some(r) = &t.regression {
        add(candle_nn::loss::mse(
            &out.narrow(1, 0, heads.regression)?,
            r,
        )?)?;
    }
    let mut start = heads.regression;
    for (n, target) in heads.classes.iter().zip(&t.classes) {
        add(candle_nn::loss::cross_entropy(
            &out.narrow(1, start, *n)?,
            target,
        )?)?;
        start += n;
    }
    total.ok_or_else(|| candle_core::Error::Msg("a network needs at least one head".into()))
}

/// Index of the largest entry of each head, per row.
pub fn argmax_heads(out: &[Vec<f32>], heads: &Heads) -> Vec<Vec<usize>> {
    out.iter()
        .map(|row| {
            let mut start = heads.regression;
            heads
                .classes
                .iter()
                .map(|&n| {
                    let head = &row[start..start + n];
                    start += n;
                    // First maximum wins ties: deterministic.
                    let mut best = 0;
                    for (i, v) in head.iter().enumerate() {
                        if *v > head[best] {
                            best = i;
                        }
                    }
                    best
                })
                .collect()
        })
        .collect()
}

/// Softmax of head `h` of one output row.
pub fn softmax_head(row: &[f32], heads: &Heads, h: usize) -> Vec<f64> {
    let start = heads.regression + heads.classes[..h].iter().sum::<usize>();
    let head = &row[start..start + heads.classes[h]];
    let m = head.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b)) as f64;
    let e: Vec<f64> = head.iter().map(|&v| (v as f64 - m).exp()).collect();
    let s: f64 = e.iter().sum();
    e.into_iter().map(|v| v / s).collect()
}

/// How long and how fast to train.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    pub learning_rate: f64,
    pub max_epochs: usize,
    /// Epochs without a lower validation loss before stopping.
    pub patience: usize,
}

/// Full-batch Adam with early stopping; returns the network with the best validation weights.
/// `train` and `validation` are (features, targets).
pub fn train(
    mut net: Mlp,
    heads: &Heads,
    (x_train, t_train): (&Tensor, &Targets),
    (x_val, t_val): (&Tensor, &Targets),
    schedule: Schedule,
) -> Result<(Mlp, TrainingLog), SurrogateError> {
    let Schedule {
        learning_rate,
        max_epochs,
        patience,
    } = schedule;
    let params = ParamsAdamW {
        lr: learning_rate,
        weight_decay: 0.0, // plain Adam: early stopping is the regulariser
        ..ParamsAdamW::default()
    };
    let mut opt = candle_nn::AdamW::new(net.all_vars(), params).map_err(ce)?;
    let mut best = net.weights()?;
    let mut best_val = f64::INFINITY;
    let mut best_epoch = 0;
    let mut last_train = f64::NAN;
    let mut epochs_run = 0;
    for epoch in 1..=max_epochs {
        epochs_run = epoch;
        let out = net.forward(x_train).map_err(ce)?;
        let l = loss(&out, heads, t_train).map_err(ce)?;
        last_train = l.to_scalar::<f32>().map_err(ce)? as f64;
        opt.backward_step(&l).map_err(ce)?;
        let val = loss(&net.forward(x_val).map_err(ce)?, heads, t_val)
            .and_then(|v| v.to_scalar::<f32>())
            .map_err(ce)? as f64;
        if !val.is_finite() || !last_train.is_finite() {
            return Err(SurrogateError::Io(format!(
                "training diverged at epoch {epoch} (loss {last_train}, validation {val}); \
                 lower surrogate.learning_rate"
            )));
        }
        if val < best_val {
            best_val = val;
            best_epoch = epoch;
            best = net.weights()?;
        } else if epoch - best_epoch >= patience {
            break;
        }
    }
    let stopped_early = epochs_run < max_epochs;
    net = Mlp::from_weights(&best)?;
    Ok((
        net,
        TrainingLog {
            epochs_run,
            best_epoch,
            best_validation_loss: best_val,
            final_training_loss: last_train,
            stopped_early,
        },
    ))
}
