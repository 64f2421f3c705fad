//! Scale-out without a scheduler: shards from the environment when asked (`--shard env`: Slurm
//! array task ids, Kubernetes JOB_COMPLETION_INDEX), `airdrop status` and `airdrop merge` on a directory that
//! shards filled, a dead shard rerun with --resume on its own, and the merged result identical to
//! a single-process run. The real-Slurm end-to-end check is scripts/slurm/ci-test.sh (in CI).

mod campaign_common;

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use campaign_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");
const RUNS: u64 = 24;

fn airdrop(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(BIN);
    c.args(args);
    for k in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "JOB_COMPLETION_INDEX",
    ] {
        c.env_remove(k);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

/// `airdrop run SPEC --out OUT --quiet EXTRA...` with `env`.
fn run_into(spec: &Path, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let mut args = vec![
        "run",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    airdrop(&args, env)
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn status_json(dir: &Path) -> (Option<i32>, serde_json::Value) {
    let o = airdrop(&["status", dir.to_str().unwrap(), "--json"], &[]);
    let v = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("status --json: {e}: {}", String::from_utf8_lossy(&o.stderr)));
    (o.status.code(), v)
}

fn setup(name: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let base = fresh_dir(name);
    let spec = base.join("spec.toml");
    std::fs::write(&spec, heavy_spec_text(name, RUNS, "lhs", 3)).unwrap();
    (base, spec)
}

/// The single-process reference: its merged content hash.
fn reference_hash(base: &Path, spec: &Path) -> String {
    let single = base.join("single");
    ok(&run_into(spec, &single, &[], &[]));
    let (code, v) = status_json(&single);
    assert_eq!(code, Some(0));
    assert_eq!(v["complete"], true);
    v["content_sha256"].as_str().unwrap().to_string()
}

#[test]
fn slurm_array_tasks_from_the_environment_fill_one_directory() {
    let (base, spec) = setup("scale-slurm");
    let want = reference_hash(&base, &spec);
    let out = base.join("array");
    for id in 0..4 {
        let id = id.to_string();
        ok(&run_into(
            &spec,
            &out,
            &["--shard", "env"],
            &[
                ("SLURM_ARRAY_TASK_ID", &id),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
        ));
    }
    // Each task wrote its own shard's parts.
    let names = parquet_files(&out);
    for k in 1..=4 {
        assert!(
            names.iter().any(|n| n.contains(&format!("-s{k}of4-"))),
            "no part of shard {k}/4 in {names:?}"
        );
    }
    let (code, v) = status_json(&out);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["rows"], RUNS);
    assert_eq!(v["content_sha256"].as_str().unwrap(), want);
    // Merge: one file, sorted, same content, and status reads it too.
    let merged = base.join("merged.parquet");
    ok(&airdrop(
        &[
            "merge",
            out.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        &[],
    ));
    let (code, v) = status_json(&merged);
    assert_eq!(code, Some(0));
    assert_eq!(v["content_sha256"].as_str().unwrap(), want);
    let ids = run_ids_of_file(&merged);
    assert_eq!(
        ids,
        (0..RUNS as i64).collect::<Vec<_>>(),
        "sorted by run_id"
    );
}

fn run_ids_of_file(f: &Path) -> Vec<i64> {
    let dir = f.parent().unwrap().join("one-file");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(f, dir.join("x.parquet")).unwrap();
    run_ids(&dir)
}

#[test]
fn indexed_job_index_with_a_count() {
    let (base, spec) = setup("scale-k8s");
    let want = reference_hash(&base, &spec);
    let out = base.join("indexed");
    for i in 0..3 {
        let i = i.to_string();
        ok(&run_into(
            &spec,
            &out,
            &["--shard", "env", "--shard-count", "3"],
            &[("JOB_COMPLETION_INDEX", &i)],
        ));
    }
    let (code, v) = status_json(&out);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["content_sha256"].as_str().unwrap(), want);
    // --shard-count without the index is refused, naming the variable.
    let o = run_into(&spec, &out, &["--shard-count", "3"], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("JOB_COMPLETION_INDEX"));
}

#[test]
fn plain_run_inside_a_job_array_runs_the_whole_campaign_and_says_so() {
    let (base, spec) = setup("scale-plain-in-array");
    let want = reference_hash(&base, &spec);
    let out = base.join("plain");
    let o = run_into(
        &spec,
        &out,
        &[],
        &[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ],
    );
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("SLURM_ARRAY_TASK_ID=0") && err.contains("--shard env"),
        "{err}"
    );
    let (code, v) = status_json(&out);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["rows"], RUNS);
    assert_eq!(v["content_sha256"].as_str().unwrap(), want);
}

/// A shard killed mid-way: status names the missing run_ids and exits 1; rerunning that shard
/// alone with --resume completes the campaign, identical to a single-process run.
#[test]
fn a_dead_shard_is_rerun_on_its_own() {
    let (base, spec) = setup("scale-dead");
    let want = reference_hash(&base, &spec);
    let out = base.join("shards");
    for k in ["1/3", "3/3"] {
        ok(&run_into(&spec, &out, &["--shard", k], &[]));
    }
    // Shard 2 dies after writing at least one part.
    let mut child = Command::new(BIN)
        .args([
            "run",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--shard",
            "2/3",
            "--quiet",
            "--threads",
            "1",
        ])
        .env("AIRDROP_TEST_RUN_DELAY_MS", "30")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !parquet_files(&out).iter().any(|n| n.contains("-s2of3-")) {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "shard 2 wrote no part"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "shard 2 finished before the kill"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    assert_eq!(child.wait().unwrap().signal(), Some(9));

    let (code, v) = status_json(&out);
    assert_eq!(code, Some(1), "incomplete campaign exits 1: {v}");
    assert_eq!(v["complete"], false);
    let missing: Vec<u64> = v["missing_run_ids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert!(!missing.is_empty());
    assert!(
        missing.iter().all(|id| id % 3 == 1),
        "only shard 2's ids are missing: {missing:?}"
    );
    // The text form names them too.
    let o = airdrop(&["status", out.to_str().unwrap()], &[]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("complete: no"), "{text}");
    assert!(text.contains(&missing[0].to_string()), "{text}");

    ok(&run_into(&spec, &out, &["--shard", "2/3", "--resume"], &[]));
    let (code, v) = status_json(&out);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["content_sha256"].as_str().unwrap(), want);
}

#[test]
fn status_refuses_what_is_not_a_campaign() {
    let base = fresh_dir("scale-not");
    let o = airdrop(&["status", base.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no result parts"));
    let o = airdrop(
        &[
            "merge",
            base.join("nope").to_str().unwrap(),
            "--out",
            "/tmp/x.parquet",
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
}

/// The shipped job scripts only use flags that `airdrop run` has, and take the shard from the
/// environment (`--shard env`, never a hard-coded K/N).
#[test]
fn shipped_job_scripts_use_existing_flags() {
    let help = ok(&airdrop(&["run", "--help"], &[]));
    let root = env!("CARGO_MANIFEST_DIR");
    let yaml = std::fs::read_to_string(format!("{root}/scripts/k8s/campaign-job.yaml")).unwrap();
    let sbatch = std::fs::read_to_string(format!("{root}/scripts/slurm/campaign.sbatch")).unwrap();
    // The container's command list, and the sbatch script's exec line.
    let k8s_cmd = &yaml[yaml.find("\"run\"").expect("the Job runs airdrop run")..];
    let k8s_cmd = &k8s_cmd[..k8s_cmd.find(']').unwrap()];
    let slurm_cmd = sbatch
        .lines()
        .find(|l| l.trim_start().starts_with("exec ") && l.contains(" run "))
        .expect("the sbatch script execs airdrop run");
    for (f, cmd) in [
        ("campaign-job.yaml", k8s_cmd),
        ("campaign.sbatch", slurm_cmd),
    ] {
        let mut flags = 0;
        let words: Vec<&str> = cmd
            .split(|c: char| c.is_whitespace() || c == '"' || c == ',')
            .filter(|w| !w.is_empty())
            .collect();
        for (i, w) in words.iter().enumerate() {
            if w.starts_with("--") && w.len() > 2 {
                flags += 1;
                assert!(help.contains(w), "{f}: `airdrop run` has no flag {w}");
                if *w == "--shard" {
                    assert_eq!(
                        words.get(i + 1),
                        Some(&"env"),
                        "{f}: the shard must come from the environment"
                    );
                }
            }
        }
        assert!(
            words.windows(2).any(|p| p == ["--shard", "env"]),
            "{f}: without --shard env every task runs the whole campaign: {cmd}"
        );
        assert!(flags >= 2, "{f}: found only {flags} flags in {cmd}");
    }
}
