//! `airdrop surrogate`: train, evaluate and query the status recogniser and the pitch-history
//! surrogate on a campaign's results (docs/surrogate.md).

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use crate::error::Error;
use crate::error::InputError;
use crate::surrogate::data::load_campaign;
use crate::surrogate::model::{evaluate, predict, train_models, SurrogateModel};
use crate::surrogate::synthetic::{write_synthetic_campaign, SyntheticOptions};

#[derive(Args, Debug)]
pub struct SurrogateArgs {
    #[command(subcommand)]
    pub command: SurrogateCommand,
}

#[derive(Subcommand, Debug)]
pub enum SurrogateCommand {
    /// Train the recogniser and the surrogate on a campaign directory; write the model file.
    Train(TrainArgs),
    /// Print confusion matrices and Fréchet-distance statistics of a model on a campaign.
    Eval(EvalArgs),
    /// Predict the pitch history and status sequence for given inputs.
    Predict(PredictArgs),
    /// Write a synthetic traction-sweep campaign (analytic stand-in for the physics).
    Synthetic(SyntheticArgs),
}

#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Campaign directory (Parquet parts with a pitch_history_deg column).
    pub dir: PathBuf,
    /// Model file to write (JSON).
    #[arg(long, value_name = "MODEL")]
    pub out: PathBuf,
    /// Seed of the split and the initial weights (default: the spec's [surrogate] seed).
    #[arg(long)]
    pub seed: Option<u64>,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Model file written by `airdrop surrogate train`.
    pub model: PathBuf,
    /// Campaign directory.
    pub dir: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct PredictArgs {
    /// Model file written by `airdrop surrogate train`.
    pub model: PathBuf,
    /// An input by dotted path, e.g. --set extraction.traction_ratio=0.3 (repeatable; inputs
    /// not given take their training median).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct SyntheticArgs {
    /// Directory to write (created if needed).
    pub dir: PathBuf,
    /// Rows to write (every 13th has status no_exit).
    #[arg(long, default_value_t = 130)]
    pub runs: usize,
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
}

fn check_out_dir(out: &Path) -> Result<(), InputError> {
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(p) = parent {
        if !p.is_dir() {
            return Err(InputError::new(
                "--out",
                out.display(),
                "its directory must exist",
            ));
        }
    }
    if out.is_dir() {
        return Err(InputError::new(
            "--out",
            out.display(),
            "is a directory, not a file",
        ));
    }
    Ok(())
}

/// Parse `PATH=VALUE` with a numeric value.
fn assignment(a: &str) -> Result<(String, f64), InputError> {
    let (path, value) = crate::scenario::paths::split_assignment(a)?;
    let v: f64 = value
        .parse()
        .map_err(|_| InputError::new(path, value, "must be a number"))?;
    Ok((path.to_string(), v))
}

pub fn surrogate(a: &SurrogateArgs) -> Result<(), Error> {
    match &a.command {
        SurrogateCommand::Train(t) => {
            check_out_dir(&t.out)?;
            let mut ds = load_campaign(&t.dir, None)?;
            if let Some(seed) = t.seed {
                ds.spec.seed = seed;
            }
            let model = train_models(&ds)?;
            model.save(&t.out)?;
            println!(
                "trained on {} ok runs of {} ({} not ok skipped): {} train, {} validation, {} test (seed {})",
                ds.len(),
                ds.rows_total,
                ds.rows_not_ok,
                model.rows_train,
                model.rows_validation,
                model.rows_test,
                model.spec.seed
            );
            println!(
                "inputs: {}; pitch history: {} points; {} traction-ratio classes, {} status sequences",
                model.input_paths.join(", "),
                model.pitch_points,
                model.spec.k_classes(),
                model.sequence_classes.len()
            );
            for (name, net) in [
                ("recogniser, K class", &model.recogniser_k),
                ("recogniser, sequence", &model.recogniser_sequence),
                ("surrogate, pitch", &model.surrogate_pitch),
                ("surrogate, sequence", &model.surrogate_sequence),
            ] {
                let l = &net.training;
                println!(
                    "{name:<22} {:>5} epochs, best validation loss {:.4} at epoch {}",
                    l.epochs_run, l.best_validation_loss, l.best_epoch
                );
            }
            println!("wrote {}", t.out.display());
            Ok(())
        }
        SurrogateCommand::Eval(e) => {
            let model = SurrogateModel::load(&e.model)?;
            let ds = load_campaign(&e.dir, Some(&model.spec))?;
            let ev = evaluate(&model, &ds)?;
            if e.json {
                println!("{}", ev.to_json());
            } else {
                print!("{}", ev.to_text());
            }
            Ok(())
        }
        SurrogateCommand::Predict(p) => {
            let model = SurrogateModel::load(&p.model)?;
            let sets = p
                .set
                .iter()
                .map(|s| assignment(s))
                .collect::<Result<Vec<_>, _>>()?;
            let pr = predict(&model, &sets)?;
            if p.json {
                // The text form carries the warning itself; JSON keeps stdout one object.
                for o in &pr.outside_training_range {
                    eprintln!(
                        "warning: {} = {} lies outside the training range [{}, {}]",
                        o.input, o.value, o.min, o.max
                    );
                }
                println!("{}", pr.to_json());
            } else {
                print!("{}", pr.to_text());
            }
            Ok(())
        }
        SurrogateCommand::Synthetic(s) => {
            if s.runs < 10 {
                return Err(InputError::new("--runs", s.runs, "must be >= 10").into());
            }
            let o = SyntheticOptions {
                runs: s.runs,
                seed: s.seed,
                ..SyntheticOptions::default()
            };
            write_synthetic_campaign(&s.dir, &o).map_err(|e| Error::io("writing", &s.dir, e))?;
            println!(
                "wrote a synthetic traction sweep of {} runs to {}",
                s.runs,
                s.dir.display()
            );
            Ok(())
        }
    }
}
