//! `airdrop run`: a Monte Carlo campaign (or one shard of it) into a directory of Parquet parts.

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;

use crate::campaign::spec::Overrides;
use crate::campaign::{run_campaign, CampaignSpec, Options, Physics, Shard};
use crate::error::Error;
use crate::error::InputError;
use crate::surrogate::spec::SurrogateSpec;

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Campaign TOML file (default: the built-in heavy-cargo dispersion).
    pub campaign: Option<PathBuf>,
    /// Output directory (default: [output] dir of the campaign, else out/<campaign name>;
    /// with --dry-run, that name plus "-dry-run").
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Run only shard K of N (run_ids with run_id % N == K - 1); shards share a directory.
    /// `--shard env`: the shard of this Slurm array task (SLURM_ARRAY_TASK_ID, _COUNT, _MIN), or
    /// with --shard-count N of this Kubernetes Indexed Job pod (JOB_COMPLETION_INDEX).
    #[arg(long, value_name = "K/N|env")]
    pub shard: Option<String>,
    /// With JOB_COMPLETION_INDEX in the environment (a Kubernetes Indexed Job): the number of
    /// shards; this process runs shard JOB_COMPLETION_INDEX + 1 of N.
    #[arg(long, value_name = "N")]
    pub shard_count: Option<u64>,
    /// Continue a campaign in DIR: run the run_ids of this shard that no part holds yet.
    #[arg(long)]
    pub resume: bool,
    /// Write only the sampled inputs (and whether the model accepts them); run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// No progress bar and no summary (errors still go to stderr).
    #[arg(long)]
    pub quiet: bool,
    /// Number of runs (replaces campaign.runs). A random or Sobol campaign grows with
    /// `--resume --runs M`: its first runs stay as they are.
    #[arg(long, value_name = "N")]
    pub runs: Option<u64>,
    /// Set a base-scenario value for every run by dotted path, e.g. --set bay.friction=0.12
    /// (repeatable; `campaign.runs=N` is --runs N). Recorded in the file metadata.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
}

pub fn run(a: &RunArgs) -> Result<(), Error> {
    let ov = Overrides {
        runs: a.runs,
        set: a.set.clone(),
    };
    let spec = match &a.campaign {
        Some(p) => CampaignSpec::from_file_with(p, &ov)?,
        None => CampaignSpec::builtin_with(&ov)?,
    };
    // The campaign reads only `pitch_history_points` of `[surrogate]`; the training keys are
    // checked here, before any run, rather than when `airdrop surrogate train` reads them.
    SurrogateSpec::of_campaign(&spec)?;
    let env = |k: &str| std::env::var(k).ok();
    let shard = shard_of(a.shard.as_deref(), a.shard_count, env)?;
    if let Some(note) = ignored_shard_environment(a.shard.as_deref(), a.shard_count, env) {
        eprintln!("{note}");
    }
    if a.threads == Some(0) {
        return Err(InputError::new("--threads", 0, "must be >= 1").into());
    }
    let out = a.out.clone().unwrap_or_else(|| {
        let d = spec.default_out_dir();
        if a.dry_run {
            let mut name = d.file_name().unwrap_or_default().to_os_string();
            name.push("-dry-run");
            d.with_file_name(name)
        } else {
            d
        }
    });
    let mut opts = Options::new(out);
    opts.threads = a.threads;
    opts.shard = shard;
    opts.resume = a.resume;
    opts.dry_run = a.dry_run;
    opts.progress = !a.quiet && std::io::stderr().is_terminal();
    // A test build's binary takes its run delay from the environment (see `test_hooks`).
    #[cfg(any(test, feature = "test-support"))]
    {
        opts.test_hooks = crate::campaign::test_hooks::TestHooks::from_env()?;
    }
    let report = run_campaign(&spec, &opts, &Physics)?;
    for w in &report.warnings {
        eprintln!("{w}");
    }
    if !a.quiet {
        print!("{}", report.render());
    }
    Ok(())
}

/// The shard this process runs: `--shard K/N`; with `--shard-count N`, a Kubernetes Indexed
/// Job's `JOB_COMPLETION_INDEX` + 1 of N; with `--shard env`, a Slurm job array's task
/// (`SLURM_ARRAY_TASK_ID` - `SLURM_ARRAY_TASK_MIN` + 1 of `SLURM_ARRAY_TASK_COUNT`); else the
/// whole campaign. The environment is read only when asked: a job array that runs one whole
/// campaign per task must not lose most of each.
pub fn shard_of(
    shard: Option<&str>,
    shard_count: Option<u64>,
    env: impl Fn(&str) -> Option<String>,
) -> Result<Shard, InputError> {
    let num = |name: &str, v: &str| -> Result<u64, InputError> {
        v.trim()
            .parse()
            .map_err(|_| InputError::new(name, v, "must be a whole number"))
    };
    let from_env = shard == Some("env");
    if let Some(s) = shard.filter(|s| *s != "env") {
        if let Some(n) = shard_count {
            return Err(InputError::new(
                "--shard-count",
                n,
                "give either --shard K/N or --shard-count N, not both",
            ));
        }
        return Shard::parse(s).map_err(|rule| InputError::new("--shard", s, rule));
    }
    if let Some(n) = shard_count {
        if n == 0 {
            return Err(InputError::new("--shard-count", 0, "must be >= 1"));
        }
        let idx = env("JOB_COMPLETION_INDEX").ok_or_else(|| {
            InputError::new(
                "JOB_COMPLETION_INDEX",
                "(unset)",
                "--shard-count needs the Indexed Job's JOB_COMPLETION_INDEX in the environment",
            )
        })?;
        let i = num("JOB_COMPLETION_INDEX", &idx)?;
        if i >= n {
            return Err(InputError::new(
                "JOB_COMPLETION_INDEX",
                i,
                format!("must be below --shard-count {n}"),
            ));
        }
        return Ok(Shard { k: i + 1, n });
    }
    if !from_env {
        return Ok(Shard::WHOLE);
    }
    if let Some(id) = env("SLURM_ARRAY_TASK_ID") {
        let id = num("SLURM_ARRAY_TASK_ID", &id)?;
        let count = env("SLURM_ARRAY_TASK_COUNT").ok_or_else(|| {
            InputError::new(
                "SLURM_ARRAY_TASK_COUNT",
                "(unset)",
                "a Slurm array task needs SLURM_ARRAY_TASK_COUNT",
            )
        })?;
        let n = num("SLURM_ARRAY_TASK_COUNT", &count)?;
        let min = match env("SLURM_ARRAY_TASK_MIN") {
            Some(m) => num("SLURM_ARRAY_TASK_MIN", &m)?,
            None => 0,
        };
        if id < min || id - min >= n {
            return Err(InputError::new(
                "SLURM_ARRAY_TASK_ID",
                id,
                format!(
                    "must lie in [{min}, {}]: submit a contiguous array, e.g. --array=0-{}",
                    min + n.saturating_sub(1),
                    n.saturating_sub(1)
                ),
            ));
        }
        return Ok(Shard { k: id - min + 1, n });
    }
    Err(InputError::new(
        "--shard",
        "env",
        "needs a Slurm job array task (SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT in the \
         environment), or --shard-count N with a Kubernetes Indexed Job's JOB_COMPLETION_INDEX",
    ))
}

/// The note a plain `airdrop run` prints when it runs inside a Slurm job array or an Indexed
/// Job without being asked to shard, so the user knows the whole campaign runs in this task.
pub fn ignored_shard_environment(
    shard: Option<&str>,
    shard_count: Option<u64>,
    env: impl Fn(&str) -> Option<String>,
) -> Option<String> {
    if shard.is_some() || shard_count.is_some() {
        return None;
    }
    ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"]
        .iter()
        .find_map(|k| env(k).map(|v| (k, v)))
        .map(|(k, v)| {
            format!(
                "note: {k}={v} is set but not used: this process runs the whole campaign. To run \
                 this task's shard, pass --shard env (and --shard-count N in an Indexed Job)."
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn explicit_shard_wins_over_the_environment() {
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            shard_of(Some("2/5"), None, &e).unwrap(),
            Shard { k: 2, n: 5 }
        );
    }

    #[test]
    fn slurm_array_task_maps_to_one_based_shard() {
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            shard_of(Some("env"), None, &e).unwrap(),
            Shard { k: 1, n: 4 }
        );
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "4"),
        ]);
        assert_eq!(
            shard_of(Some("env"), None, &e).unwrap(),
            Shard { k: 4, n: 4 }
        );
        // A non-contiguous array cannot be mapped onto shards.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        let err = shard_of(Some("env"), None, &e).unwrap_err();
        assert_eq!(err.path, "SLURM_ARRAY_TASK_ID");
        let e = env(&[("SLURM_ARRAY_TASK_ID", "1")]);
        assert_eq!(
            shard_of(Some("env"), None, &e).unwrap_err().path,
            "SLURM_ARRAY_TASK_COUNT"
        );
    }

    #[test]
    fn indexed_job_needs_a_count_and_the_index() {
        let e = env(&[("JOB_COMPLETION_INDEX", "2")]);
        assert_eq!(shard_of(None, Some(8), &e).unwrap(), Shard { k: 3, n: 8 });
        // Without --shard-count the index alone is not used.
        assert_eq!(shard_of(None, None, &e).unwrap(), Shard::WHOLE);
        let none = env(&[]);
        assert_eq!(
            shard_of(None, Some(8), &none).unwrap_err().path,
            "JOB_COMPLETION_INDEX"
        );
        let e = env(&[("JOB_COMPLETION_INDEX", "8")]);
        assert!(shard_of(None, Some(8), &e).is_err());
        assert!(shard_of(Some("1/2"), Some(2), &none).is_err());
    }

    #[test]
    fn plain_run_in_a_job_array_runs_the_whole_campaign_and_says_so() {
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(shard_of(None, None, &e).unwrap(), Shard::WHOLE);
        let note = ignored_shard_environment(None, None, &e).unwrap();
        assert!(note.contains("SLURM_ARRAY_TASK_ID=0") && note.contains("--shard env"));
        assert_eq!(ignored_shard_environment(Some("env"), None, &e), None);
        assert_eq!(ignored_shard_environment(None, None, env(&[])), None);
        let k8s = env(&[("JOB_COMPLETION_INDEX", "2")]);
        assert!(ignored_shard_environment(None, None, &k8s)
            .unwrap()
            .contains("JOB_COMPLETION_INDEX=2"));
        assert_eq!(
            shard_of(Some("env"), Some(8), &k8s).unwrap(),
            Shard { k: 3, n: 8 }
        );
        assert_eq!(
            shard_of(Some("env"), None, env(&[])).unwrap_err().path,
            "--shard"
        );
    }

    #[test]
    fn no_shard_anywhere_is_the_whole_campaign() {
        assert_eq!(shard_of(None, None, env(&[])).unwrap(), Shard::WHOLE);
    }
}
