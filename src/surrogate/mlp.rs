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

use crate::error::Error;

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

pub(crate) fn ce(e: candle_core::Error) -> Error {
    Error::Network(e)
}

/// A network held as candle variables.
pub struct Mlp {
    vars: Vec<(Var, Var)>,
}

impl Mlp {
    /// He-uniform weights U(-sqrt(6 / fan_in), +sqrt(6 / fan_in)) (keeps the ReLU activations'
    /// variance from layer to layer), zero biases, from a Xoshiro256++ stream of `seed`.
    pub fn init(sizes: &[usize], seed: u64) -> Result<Mlp, Error> {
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

    pub fn from_weights(w: &MlpWeights) -> Result<Mlp, Error> {
        let dev = Device::Cpu;
        let mut vars = Vec::new();
        for l in &w.layers {
            if l.weight.len() != l.in_dim * l.out_dim || l.bias.len() != l.out_dim {
                return Err(Error::Numerical(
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

    pub fn weights(&self) -> Result<MlpWeights, Error> {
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
    pub fn predict(&self, rows: &[Vec<f32>]) -> Result<Vec<Vec<f32>>, Error> {
        let x = matrix(rows)?;
        self.forward(&x)
            .and_then(|y| y.to_vec2::<f32>())
            .map_err(ce)
    }
}

/// A `rows x cols` f32 tensor.
pub fn matrix(rows: &[Vec<f32>]) -> Result<Tensor, Error> {
    let cols = rows.first().map_or(0, Vec::len);
    let flat: Vec<f32> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    Tensor::from_vec(flat, (rows.len(), cols), &Device::Cpu).map_err(ce)
}

/// Class indices as the u32 tensor candle's cross entropy takes.
pub fn labels(classes: &[usize]) -> Result<Tensor, Error> {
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
    pub fn new(regression: Option<&[Vec<f32>]>, classes: &[&[usize]]) -> Result<Targets, Error> {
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
) -> Result<(Mlp, TrainingLog), Error> {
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
            return Err(Error::Numerical(format!(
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Second formulation of the forward pass: plain f64 loops over the stored weights.
    fn forward_f64(w: &MlpWeights, x: &[f64]) -> Vec<f64> {
        let mut h = x.to_vec();
        for (i, l) in w.layers.iter().enumerate() {
            let mut o = l.bias.clone();
            for r in 0..l.out_dim {
                for c in 0..l.in_dim {
                    o[r] += l.weight[r * l.in_dim + c] * h[c];
                }
            }
            if i + 1 < w.layers.len() {
                o.iter_mut().for_each(|v| *v = v.max(0.0));
            }
            h = o;
        }
        h
    }

    #[test]
    fn forward_pass_matches_plain_loops() {
        let net = Mlp::init(&[5, 7, 3], 11).unwrap();
        let w = net.weights().unwrap();
        let rows: Vec<Vec<f32>> = (0..4)
            .map(|i| (0..5).map(|j| ((i * 5 + j) as f32 * 0.37).sin()).collect())
            .collect();
        let out = net.predict(&rows).unwrap();
        for (r, o) in rows.iter().zip(&out) {
            let x: Vec<f64> = r.iter().map(|&v| v as f64).collect();
            let want = forward_f64(&w, &x);
            // f32 sums of <= 7 terms of order 1: a few f32 ulps (1e-7 each) per layer.
            for (a, b) in o.iter().zip(&want) {
                assert!((*a as f64 - b).abs() < 1e-5, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn init_is_seeded_and_he_bounded() {
        let a = Mlp::init(&[16, 8, 2], 3).unwrap().weights().unwrap();
        let b = Mlp::init(&[16, 8, 2], 3).unwrap().weights().unwrap();
        let c = Mlp::init(&[16, 8, 2], 4).unwrap().weights().unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        for l in &a.layers {
            let bound = (6.0 / l.in_dim as f64).sqrt();
            assert!(l.weight.iter().all(|w| w.abs() <= bound));
            assert!(l.bias.iter().all(|&b| b == 0.0));
        }
    }

    #[test]
    fn loss_is_mse_plus_cross_entropy_per_head() {
        // Two rows, a 2-wide regression block and heads of 3 and 2 classes, by hand in f64.
        let out = [
            vec![0.5f32, -1.0, 1.0, 2.0, 0.0, 0.3, -0.3],
            vec![0.0, 2.0, -1.0, 0.0, 1.0, 1.0, 0.0],
        ];
        let reg = [vec![1.0f32, -1.0], vec![0.5, 1.0]];
        let (c1, c2) = ([1usize, 2], [0usize, 1]);
        let heads = Heads {
            regression: 2,
            classes: vec![3, 2],
        };
        let t = Targets::new(Some(&reg), &[&c1, &c2]).unwrap();
        let l = loss(&matrix(&out).unwrap(), &heads, &t)
            .unwrap()
            .to_scalar::<f32>()
            .unwrap() as f64;
        let mut mse = 0.0;
        for r in 0..2 {
            for k in 0..2 {
                mse += (out[r][k] as f64 - reg[r][k] as f64).powi(2);
            }
        }
        mse /= 4.0;
        let ce = |logits: &[f32], c: usize| -> f64 {
            let z: f64 = logits.iter().map(|&v| (v as f64).exp()).sum();
            z.ln() - logits[c] as f64
        };
        let ce1 = (ce(&out[0][2..5], c1[0]) + ce(&out[1][2..5], c1[1])) / 2.0;
        let ce2 = (ce(&out[0][5..7], c2[0]) + ce(&out[1][5..7], c2[1])) / 2.0;
        // f32 evaluation of terms of order 1: 1e-6 is about ten f32 ulps.
        assert!((l - (mse + ce1 + ce2)).abs() < 1e-6, "{l}");
        // Row 0: head 1 is (1, 2, 0), head 2 (0.3, -0.3); row 1: (-1, 0, 1) and (1, 0).
        assert_eq!(argmax_heads(&out, &heads), vec![vec![1, 0], vec![2, 0]]);
        let p = softmax_head(&out[0], &heads, 1);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((p[0] - 1.0 / (1.0 + (-0.6f64).exp())).abs() < 1e-7);
    }

    #[test]
    fn training_learns_and_keeps_the_best_validation_weights() {
        // A learnable problem: class = sign of x0 + x1. Full batch, 40 train, 20 validation.
        let pts = |n: usize, off: usize| -> (Vec<Vec<f32>>, Vec<usize>) {
            let x: Vec<Vec<f32>> = (0..n)
                .map(|i| {
                    let t = (i + off) as f32;
                    vec![(t * 0.71).sin(), (t * 1.37).cos()]
                })
                .collect();
            let c = x.iter().map(|r| usize::from(r[0] + r[1] > 0.0)).collect();
            (x, c)
        };
        let (xt, ct) = pts(40, 0);
        let (xv, cv) = pts(20, 1000);
        let heads = Heads {
            regression: 0,
            classes: vec![2],
        };
        let tt = Targets::new(None, &[&ct]).unwrap();
        let tv = Targets::new(None, &[&cv]).unwrap();
        let (xt, xv) = (matrix(&xt).unwrap(), matrix(&xv).unwrap());
        let net = Mlp::init(&[2, 16, 2], 5).unwrap();
        let l0 = loss(&net.forward(&xv).unwrap(), &heads, &tv)
            .unwrap()
            .to_scalar::<f32>()
            .unwrap() as f64;
        let schedule = Schedule {
            learning_rate: 0.02,
            max_epochs: 400,
            patience: 50,
        };
        let (net, log) = train(net, &heads, (&xt, &tt), (&xv, &tv), schedule).unwrap();
        let lv = loss(&net.forward(&xv).unwrap(), &heads, &tv)
            .unwrap()
            .to_scalar::<f32>()
            .unwrap() as f64;
        // The returned weights are those of the best epoch: their validation loss is the
        // logged best, recomputed bit for bit.
        assert_eq!(lv, log.best_validation_loss);
        assert!(lv < 0.5 * l0, "validation loss {l0} -> {lv}");
        let acc = argmax_heads(&net.predict(&pts(20, 1000).0).unwrap(), &heads)
            .iter()
            .zip(&cv)
            .filter(|(p, c)| p[0] == **c)
            .count();
        assert!(acc >= 18, "{acc} of 20");
    }
}
