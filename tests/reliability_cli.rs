//! Regression tests of the command line under hostile or careless use: sizes that would
//! exhaust memory, metadata that lies, writers that collide, outputs in the wrong place.
//! Each runs the binary under a 2 GB address-space limit and a timeout, so a regression fails
//! instead of taking the machine down.

mod campaign_common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

use campaign_common::{campaigns_dir, fresh_dir};

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");
/// Address-space limit of every child (`prlimit --as`): an unbounded allocation aborts it.
const AS_LIMIT: &str = "--as=2000000000";

fn command(args: &[&str], cwd: &Path) -> Command {
    let mut c = Command::new("prlimit");
    c.arg(AS_LIMIT)
        .arg("--")
        .arg(BIN)
        .args(args)
        .current_dir(cwd);
    c
}

/// Run to completion within `secs` seconds (killed and failed otherwise).
fn airdrop_within(args: &[&str], cwd: &Path, secs: u64) -> Output {
    wait_within(spawn(args, cwd), secs, args)
}

fn airdrop(args: &[&str], cwd: &Path) -> Output {
    airdrop_within(args, cwd, 60)
}

/// A child whose output goes to files (a pipe read only at the end would block a child that
/// prints more than the pipe holds).
struct Running {
    child: Child,
    out: PathBuf,
    err: PathBuf,
}

fn spawn(args: &[&str], cwd: &Path) -> Running {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let base = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reliability-out");
    std::fs::create_dir_all(&base).unwrap();
    let tag = format!("{}-{n}", std::process::id());
    let (out, err) = (
        base.join(format!("{tag}.out")),
        base.join(format!("{tag}.err")),
    );
    let child = command(args, cwd)
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("spawn airdrop");
    Running { child, out, err }
}

fn wait_within(mut r: Running, secs: u64, what: &[&str]) -> Output {
    let t = Instant::now();
    loop {
        if let Some(status) = r.child.try_wait().unwrap() {
            let o = Output {
                status,
                stdout: std::fs::read(&r.out).unwrap(),
                stderr: std::fs::read(&r.err).unwrap(),
            };
            let _ = std::fs::remove_file(&r.out);
            let _ = std::fs::remove_file(&r.err);
            return o;
        }
        if t.elapsed() > Duration::from_secs(secs) {
            let _ = r.child.kill();
            let _ = r.child.wait();
            panic!("{what:?} did not end within {secs} s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn assert_exit(o: &Output, code: i32, needle: &str) {
    assert_eq!(o.status.code(), Some(code), "{}", text(o));
    assert!(text(o).contains(needle), "lacks {needle:?}: {}", text(o));
}

/// Every file name in `dir`, hidden ones included, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

/// A missile campaign of `runs` runs (about 13 ms a run), written into `dir` as `NAME.toml`.
fn missile_spec(dir: &Path, name: &str, runs: u64, extra: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(
        &p,
        format!(
            "[campaign]\nname = \"{name}\"\nruns = {runs}\nseed = 5\nsampler = \"random\"\n\
             scenario = \"{}\"\n[output]\nrows_per_part = 8\n[dispersion]\n\
             \"payload.angle_of_attack_deg\" = {{ dist = \"uniform\", low = 10.0, high = 30.0 }}\n{extra}",
            campaigns_dir().join("missile-line-sail.toml").display()
        ),
    )
    .unwrap();
    p
}

#[test]
fn sizes_that_exhaust_memory_are_refused_before_allocating() {
    let d = fresh_dir("rel-sizes");
    let ms = campaigns_dir().join("missile-line-sail.toml");
    let ms = ms.to_str().unwrap();
    let o = airdrop_within(
        &["simulate", ms, "--set", "line.segments=2147483648"],
        &d,
        10,
    );
    assert_exit(&o, 2, "line.segments");
    let o = airdrop_within(&["simulate", ms, "--set", "line.segments=20000000"], &d, 10);
    assert_exit(&o, 2, "at most 1000");
    let choice = missile_spec(
        &d,
        "choice",
        4,
        "\"line.segments\" = { dist = \"choice\", values = [20, 2147483648] }\n",
    );
    let o = airdrop_within(&["run", choice.to_str().unwrap(), "--dry-run"], &d, 20);
    assert_exit(&o, 2, "line.segments");
    let grid = d.join("grid.toml");
    std::fs::write(
        &grid,
        format!(
            "[campaign]\nname = \"grid\"\nseed = 1\nsampler = \"grid\"\nscenario = \"{}\"\n\
             [dispersion]\n\"extraction.traction_ratio\" = {{ dist = \"linspace\", start = 0.1, \
             stop = 4.0, num = 1099511627776 }}\n",
            campaigns_dir().join("heavy-cargo.toml").display()
        ),
    )
    .unwrap();
    let o = airdrop_within(&["run", grid.to_str().unwrap(), "--dry-run"], &d, 20);
    assert_exit(&o, 2, "num must be <= 4294967295");
    // The campaign's own `[surrogate]` key, and a training key (the surrogate's, checked before
    // any run all the same).
    for (name, table, key) in [
        (
            "pitch",
            "[surrogate]\npitch_history_points = 1000000000000\n",
            "surrogate.pitch_history_points",
        ),
        (
            "bins",
            "[surrogate]\ntraction_ratio_bins = [0.1, 1.0, 0.5]\n",
            "surrogate.traction_ratio_bins",
        ),
    ] {
        let spec = missile_spec(&d, name, 4, table);
        let o = airdrop_within(&["run", spec.to_str().unwrap(), "--out", name], &d, 20);
        assert_exit(&o, 2, key);
        assert!(!d.join(name).exists(), "{name}: nothing written on refusal");
    }
    // A legal grid as long as a campaign: counted, not built.
    std::fs::write(
        &grid,
        std::fs::read_to_string(&grid)
            .unwrap()
            .replace("num = 1099511627776", "num = 4294967295"),
    )
    .unwrap();
    let o = airdrop_within(
        &[
            "run",
            grid.to_str().unwrap(),
            "--dry-run",
            "--shard",
            "1/4294967295",
        ],
        &d,
        30,
    );
    assert_exit(&o, 0, "sampled 1 runs");
}

#[test]
fn sizes_that_exhaust_memory_plot_bins_are_bounded() {
    let d = fresh_dir("rel-plot");
    let spec = missile_spec(&d, "p", 4, "");
    let o = airdrop(
        &[
            "run",
            spec.to_str().unwrap(),
            "--out",
            "p",
            "--threads",
            "1",
        ],
        &d,
    );
    assert_exit(&o, 0, "runs");
    for flag in ["--bins", "--sail-bins"] {
        let o = airdrop_within(
            &["plot", "p", "--out", "charts", flag, "1000000000"],
            &d,
            20,
        );
        assert_exit(&o, 2, flag);
    }
}

/// Rewrite every part of `dir` with `airdrop.runs` set to `runs`.
fn craft_runs_metadata(dir: &Path, runs: &str) {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    use parquet::arrow::ArrowWriter;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("parquet") {
            continue;
        }
        let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&p).unwrap()).unwrap();
        let schema = b.schema().clone();
        let mut md: Vec<(String, String)> = b
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .unwrap()
            .iter()
            .filter(|kv| kv.key != "ARROW:schema")
            .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
            .collect();
        for (k, v) in md.iter_mut() {
            if k == "airdrop.runs" {
                *v = runs.to_string();
            }
        }
        let batches: Vec<_> = b.build().unwrap().map(|r| r.unwrap()).collect();
        let props = airdrop_mc::output::table::writer_properties(&md);
        let mut w =
            ArrowWriter::try_new(std::fs::File::create(&p).unwrap(), schema, Some(props)).unwrap();
        for batch in &batches {
            w.write(batch).unwrap();
        }
        w.close().unwrap();
    }
}

#[test]
fn sizes_that_exhaust_memory_status_and_merge_follow_the_disk_not_the_metadata() {
    let d = fresh_dir("rel-meta");
    let spec = missile_spec(&d, "m", 12, "");
    let o = airdrop(
        &[
            "run",
            spec.to_str().unwrap(),
            "--out",
            "m",
            "--threads",
            "1",
        ],
        &d,
    );
    assert_exit(&o, 0, "runs");
    for runs in ["18446744073709551615", "1099511627776", "4294967295"] {
        craft_runs_metadata(&d.join("m"), runs);
        let o = airdrop_within(&["status", "m", "--json"], &d, 20);
        // Incomplete (exit 1), never a panic (101) or an abort (134).
        assert_eq!(o.status.code(), Some(1), "{runs}: {}", text(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let runs_n: u64 = runs.parse().unwrap();
        assert_eq!(v["missing_count"].as_u64(), Some(runs_n - 12), "{runs}");
        assert_eq!(v["missing_ranges"], serde_json::json!([[12, runs_n - 1]]));
        assert_eq!(v["missing_run_ids"].as_array().unwrap().len(), 100_000);
        let o = airdrop_within(&["merge", "m", "--out", "all.parquet"], &d, 20);
        assert_exit(&o, 0, "12 rows");
    }
}

#[test]
fn shard_lock_one_shard_count_per_directory() {
    let d = fresh_dir("rel-shards");
    let spec = missile_spec(&d, "s", 12, "");
    let spec = spec.to_str().unwrap();
    let o = airdrop(
        &[
            "run",
            spec,
            "--out",
            "x",
            "--shard",
            "1/2",
            "--threads",
            "1",
        ],
        &d,
    );
    assert_exit(&o, 0, "runs");
    let before = listing(&d.join("x"));
    for shard in [None, Some("1/3"), Some("2/3"), Some("1/1")] {
        let mut args = vec!["run", spec, "--out", "x", "--threads", "1"];
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let o = airdrop(&args, &d);
        assert_exit(&o, 2, "shard count 2");
        assert!(text(&o).contains("to recover"), "{}", text(&o));
        // Refused: nothing written, not even a lock file.
        assert_eq!(listing(&d.join("x")), before, "{shard:?}");
        let mut resume = args.clone();
        resume.push("--resume");
        assert_exit(&airdrop(&resume, &d), 2, "shard count 2");
    }
    // The same count goes on, and the directory completes.
    let o = airdrop(
        &[
            "run",
            spec,
            "--out",
            "x",
            "--shard",
            "2/2",
            "--threads",
            "1",
        ],
        &d,
    );
    assert_exit(&o, 0, "runs");
    assert_exit(&airdrop(&["status", "x"], &d), 0, "complete: yes");
}

#[test]
fn shard_lock_refused_directory_gets_no_lock_file() {
    let d = fresh_dir("rel-nolock");
    let spec = missile_spec(&d, "n", 4, "");
    std::fs::create_dir_all(d.join("n")).unwrap();
    std::fs::write(d.join("n").join("notes.parquet"), b"not a part").unwrap();
    let o = airdrop(&["run", spec.to_str().unwrap(), "--out", "n"], &d);
    assert_exit(&o, 2, "notes.parquet");
    assert_eq!(listing(&d.join("n")), vec!["notes.parquet".to_string()]);
}

#[test]
fn shard_lock_complete_campaign_is_summarised_without_writing() {
    // (The tests run as root, which a read-only mode does not stop: the check is that nothing
    // is written, which is what a read-only directory needs.)
    let d = fresh_dir("rel-readonly");
    let spec = missile_spec(&d, "r", 8, "");
    let spec = spec.to_str().unwrap();
    assert_exit(
        &airdrop(&["run", spec, "--out", "r", "--threads", "1"], &d),
        0,
        "runs",
    );
    for e in std::fs::read_dir(d.join("r")).unwrap() {
        let p = e.unwrap().path();
        if p.file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with(".lock-")
        {
            std::fs::remove_file(p).unwrap();
        }
    }
    let before = listing(&d.join("r"));
    let o = airdrop(&["run", spec, "--out", "r", "--threads", "1"], &d);
    assert_exit(&o, 0, "status: ok 8");
    assert_eq!(listing(&d.join("r")), before);
}

#[test]
fn merge_writes_inside_the_campaign_is_refused() {
    let d = fresh_dir("rel-merge-in");
    let spec = missile_spec(&d, "g", 8, "");
    assert_exit(
        &airdrop(
            &[
                "run",
                spec.to_str().unwrap(),
                "--out",
                "g",
                "--threads",
                "1",
            ],
            &d,
        ),
        0,
        "runs",
    );
    let before = listing(&d.join("g"));
    let part = before
        .iter()
        .find(|n| n.starts_with("part-"))
        .unwrap()
        .clone();
    for out in [
        "g/all.parquet".to_string(),
        format!("g/{part}"),
        "g/../g/x.parquet".to_string(),
        format!("{}/g/y.parquet", d.display()),
    ] {
        let o = airdrop(&["merge", "g", "--out", &out], &d);
        assert_exit(&o, 2, "inside the campaign directory");
        assert_eq!(listing(&d.join("g")), before, "{out}");
    }
    assert_exit(
        &airdrop(&["merge", "g", "--out", "all.parquet"], &d),
        0,
        "8 rows",
    );
    assert_exit(&airdrop(&["status", "g"], &d), 0, "complete: yes");
}

#[test]
fn merge_of_identical_duplicate_parts_is_not_called_incomplete() {
    let d = fresh_dir("rel-merge-dup");
    let spec = missile_spec(&d, "u", 8, "");
    assert_exit(
        &airdrop(
            &[
                "run",
                spec.to_str().unwrap(),
                "--out",
                "u",
                "--threads",
                "1",
            ],
            &d,
        ),
        0,
        "runs",
    );
    std::fs::create_dir_all(d.join("both")).unwrap();
    for e in std::fs::read_dir(d.join("u")).unwrap() {
        let p = e.unwrap().path();
        let n = p.file_name().unwrap().to_string_lossy().to_string();
        if n.ends_with(".parquet") {
            std::fs::copy(&p, d.join("both").join(&n)).unwrap();
            // The same rows under a second name: a copy gathered twice.
            let dup = n.replace("-000000", "-100000");
            std::fs::copy(&p, d.join("both").join(dup)).unwrap();
        }
    }
    let o = airdrop(&["merge", "both", "--out", "m.parquet"], &d);
    assert_exit(&o, 0, "identical copies");
    assert!(!text(&o).contains("incomplete"), "{}", text(&o));
}

#[test]
fn runs_that_never_end_campaign_dispersing_the_step_is_refused() {
    let d = fresh_dir("rel-dt");
    let spec = missile_spec(
        &d,
        "dt",
        4,
        "\"solver.line_dt_s\" = { dist = \"choice\", values = [2e-4, 1e-300] }\n",
    );
    let o = airdrop_within(&["run", spec.to_str().unwrap(), "--dry-run"], &d, 20);
    assert_exit(&o, 2, "at most 10000000 steps");
}

#[test]
fn line_never_stretches_gets_a_status_of_its_own() {
    let d = fresh_dir("rel-nostretch");
    let o = airdrop(
        &[
            "simulate",
            "--set",
            "solver.line_time_limit_s=0.1",
            "--json",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "no_stretch");
    assert!(v["error"].as_str().unwrap().contains("did not stretch"));
    assert!(v["peak_line_tension_n"].is_null());
    assert!(v["line_sail"].is_null());
}

/// Start a writer that runs for a while, and wait until it holds its shard lock.
fn start_writer(d: &Path, spec: &str, out: &str, shard: Option<&str>) -> Running {
    let mut args = vec!["run", spec, "--out", out, "--threads", "1"];
    if let Some(s) = shard {
        args.extend(["--shard", s]);
    }
    let child = spawn(&args, d);
    let t = Instant::now();
    loop {
        let has_lock = std::fs::read_dir(d.join(out))
            .map(|rd| {
                rd.filter_map(Result::ok)
                    .any(|e| e.file_name().to_string_lossy().starts_with(".lock-"))
            })
            .unwrap_or(false);
        if has_lock {
            return child;
        }
        assert!(
            t.elapsed() < Duration::from_secs(30),
            "the writer never locked"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn concurrent_writers_of_every_kind_on_one_directory() {
    let d = fresh_dir("rel-concurrent");
    // Long enough (about 5 s on one thread) that the intruders meet it running.
    let spec = missile_spec(&d, "c", 400, "");
    let spec = spec.to_str().unwrap();
    let survivor = start_writer(&d, spec, "c", None);
    let intruders: [&[&str]; 6] = [
        &["run", spec, "--out", "c", "--threads", "1"],
        &["run", spec, "--out", "c", "--threads", "1", "--resume"],
        &[
            "run",
            spec,
            "--out",
            "c",
            "--threads",
            "1",
            "--shard",
            "2/2",
        ],
        &[
            "run",
            spec,
            "--out",
            "c",
            "--threads",
            "1",
            "--shard",
            "1/3",
        ],
        &[
            "run",
            spec,
            "--out",
            "c",
            "--threads",
            "1",
            "--shard",
            "1/1",
            "--resume",
        ],
        &["run", spec, "--out", "c", "--dry-run"],
    ];
    for args in intruders {
        let o = airdrop_within(args, &d, 30);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
    }
    let o = wait_within(survivor, 120, &["survivor"]);
    assert_exit(&o, 0, "status: ok 400");
    assert_exit(&airdrop(&["status", "c"], &d), 0, "complete: yes");
    // And a sharded survivor refuses an unsharded intruder the same way.
    let survivor = start_writer(&d, spec, "c2", Some("1/2"));
    let o = airdrop_within(&["run", spec, "--out", "c2", "--threads", "1"], &d, 30);
    // Refused for the running writer's count (its lock, or the manifest it wrote first).
    assert_exit(&o, 2, "--shard 1/1");
    let o = airdrop_within(
        &[
            "run",
            spec,
            "--out",
            "c2",
            "--threads",
            "1",
            "--shard",
            "1/2",
        ],
        &d,
        30,
    );
    assert_exit(&o, 2, "another airdrop process is running shard 1/2");
    assert_exit(&wait_within(survivor, 120, &["survivor"]), 0, "runs");
    let o = airdrop(
        &[
            "run",
            spec,
            "--out",
            "c2",
            "--threads",
            "1",
            "--shard",
            "2/2",
        ],
        &d,
    );
    assert_exit(&o, 0, "runs");
    assert_exit(&airdrop(&["status", "c2"], &d), 0, "complete: yes");
}

#[test]
fn smaller_ones_are_refused_with_exit_2() {
    let d = fresh_dir("rel-small");
    let heavy = campaigns_dir().join("heavy-cargo.toml");
    let spec_with = |name: &str, dispersion: &str| {
        let p = d.join("s.toml");
        std::fs::write(
            &p,
            format!(
                "[campaign]\nname = \"{name}\"\nruns = 4\nseed = 1\nsampler = \"random\"\n\
                 scenario = \"{}\"\n[dispersion]\n{dispersion}\n",
                heavy.display()
            ),
        )
        .unwrap();
        p
    };
    // A 5000-character name passed validation, then failed with "File name too long".
    let p = spec_with(
        &"a".repeat(5000),
        "\"bay.friction\" = { dist = \"uniform\", low = 0.05, high = 0.1 }",
    );
    let o = airdrop(&["run", p.to_str().unwrap(), "--dry-run"], &d);
    assert_exit(&o, 2, "campaign.name");
    // lognormal with mu = -1000 sampled exactly 0.0, outside its support.
    let p = spec_with(
        "ln",
        "\"bay.friction\" = { dist = \"lognormal\", mu = -1000.0, sigma = 1.0 }",
    );
    let o = airdrop(&["run", p.to_str().unwrap(), "--dry-run"], &d);
    assert_exit(&o, 2, "extreme quantiles");
    // A file that is not TOML: its content is not echoed, only the position.
    let secret = d.join("shadow");
    std::fs::write(&secret, "root:$6$secretHASH:19000:0:99999:7:::\n").unwrap();
    let o = airdrop(&["simulate", secret.to_str().unwrap()], &d);
    assert_exit(&o, 2, "line 1, column");
    assert!(!text(&o).contains("secretHASH"), "{}", text(&o));
    let p = spec_with("sh", "");
    let c = std::fs::read_to_string(&p)
        .unwrap()
        .replace(&heavy.display().to_string(), &secret.display().to_string());
    std::fs::write(&p, c).unwrap();
    let o = airdrop(&["run", p.to_str().unwrap(), "--dry-run"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(!text(&o).contains("secretHASH"), "{}", text(&o));
    // bag.gap_m = 100 gave exit 0 and status failed.
    let o = airdrop(&["simulate", "--set", "bag.gap_m=100"], &d);
    assert_exit(&o, 2, "bag.gap_m");
}

#[test]
fn surrogate_train_on_one_class_is_refused() {
    let d = fresh_dir("rel-one-class");
    let p = d.join("k.toml");
    std::fs::write(
        &p,
        format!(
            "[campaign]\nname = \"k\"\nruns = 12\nseed = 1\nsampler = \"random\"\n\
             scenario = \"{}\"\n[dispersion]\n\
             \"extraction.traction_ratio\" = {{ dist = \"uniform\", low = 1.1, high = 1.9 }}\n\
             [surrogate]\npitch_history_points = 16\n",
            campaigns_dir().join("heavy-cargo.toml").display()
        ),
    )
    .unwrap();
    assert_exit(
        &airdrop(&["run", p.to_str().unwrap(), "--out", "k"], &d),
        0,
        "runs",
    );
    let o = airdrop(&["surrogate", "train", "k", "--out", "m.json"], &d);
    assert_exit(&o, 2, "one traction-ratio class");
    assert!(!d.join("m.json").exists());
}

/// A directory whose only trace of another shard count is that count's manifest (its parts not
/// written yet) is refused too: the manifest's name is read under its hidden prefix.
#[test]
fn shard_lock_another_count_seen_from_its_manifest_alone() {
    let base = fresh_dir("shard-count-manifest");
    let spec = missile_spec(&base, "shard-count-manifest", 4, "");
    let out = base.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("_manifest-part-0123abcd-s1of2.parquet"), "{}").unwrap();
    let o = airdrop(
        &[
            "run",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &base,
    );
    assert_exit(&o, 2, "shard");
    assert_eq!(listing(&out), vec!["_manifest-part-0123abcd-s1of2.parquet"]);
}

/// `status --json`'s content hash of a complete campaign.
fn content_sha256(cwd: &Path, dir: &str) -> String {
    let o = airdrop(&["status", dir, "--json"], cwd);
    assert_exit(&o, 0, "content_sha256");
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    j["content_sha256"].as_str().unwrap().to_string()
}

/// Every row of a Parquet file as the plain arrow reader decodes it (no checksum), or the
/// reader's error.
fn decode_plain(path: &Path) -> Result<Vec<arrow_array::RecordBatch>, String> {
    let f = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let b = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .map_err(|e| e.to_string())?;
    b.build()
        .map_err(|e| e.to_string())?
        .map(|r| r.map_err(|e| e.to_string()))
        .collect()
}

/// Flip one bit inside a double column's data page such that the file still decodes, to other
/// values: the damage only a checksum can see. Returns the column's name.
fn flip_a_bit_that_still_decodes(part: &Path) -> String {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let good = std::fs::read(part).unwrap();
    let want = decode_plain(part).unwrap();
    let meta = SerializedFileReader::new(std::fs::File::open(part).unwrap())
        .unwrap()
        .metadata()
        .clone();
    let trial = part.with_extension("trial");
    for rg in meta.row_groups() {
        for c in rg.columns() {
            if c.column_type() != parquet::basic::Type::DOUBLE {
                continue;
            }
            // The data page comes after the dictionary page: its values end the chunk.
            let (start, len) = c.byte_range();
            let data_start = c.data_page_offset() as u64;
            for back in 1..=16u64 {
                let at = (start + len - back) as usize;
                if (at as u64) < data_start + 16 {
                    break;
                }
                let mut bad = good.clone();
                bad[at] ^= 0x01;
                std::fs::write(&trial, &bad).unwrap();
                if decode_plain(&trial).is_ok_and(|got| got != want) {
                    std::fs::rename(&trial, part).unwrap();
                    return c.column_path().string();
                }
            }
        }
    }
    panic!("no bit of a double column's data page decodes to other values");
}

#[test]
fn bit_flip_inside_a_data_page_is_caught_by_status_merge_and_resume() {
    let d = fresh_dir("rel-bitflip");
    let spec = missile_spec(&d, "f", 16, "");
    let text_spec = std::fs::read_to_string(&spec).unwrap().replace(
        "rows_per_part = 8",
        "rows_per_part = 8\ncompression = \"none\"",
    );
    std::fs::write(&spec, text_spec).unwrap();
    let s = spec.to_str().unwrap();
    assert_exit(&airdrop(&["run", s, "--out", "f"], &d), 0, "runs");
    let hash_before = content_sha256(&d, "f");
    let part = listing(&d.join("f"))
        .into_iter()
        .filter(|n| n.starts_with("part-"))
        .nth(1)
        .unwrap();
    let column = flip_a_bit_that_still_decodes(&d.join("f").join(&part));
    // The plain reader sees nothing wrong: the checksum is what tells.
    assert!(decode_plain(&d.join("f").join(&part)).is_ok(), "{column}");
    let before = listing(&d.join("f"));
    let o = airdrop(&["status", "f"], &d);
    assert_exit(&o, 1, &part);
    assert!(text(&o).contains("damaged"), "{}", text(&o));
    let o = airdrop(&["merge", "f", "--out", "m.parquet"], &d);
    assert_exit(&o, 2, &part);
    assert!(!d.join("m.parquet").exists());
    let o = airdrop(&["run", s, "--out", "f", "--resume"], &d);
    assert_exit(&o, 2, &part);
    assert!(text(&o).contains("damaged"), "{}", text(&o));
    assert_eq!(listing(&d.join("f")), before, "a refusal writes nothing");
    // The recovery the message gives: delete the part, resume; its runs come back bit for bit.
    std::fs::remove_file(d.join("f").join(&part)).unwrap();
    assert_exit(
        &airdrop(&["run", s, "--out", "f", "--resume"], &d),
        0,
        "runs",
    );
    assert_eq!(content_sha256(&d, "f"), hash_before);
    // A merged file carries a checksum of its own.
    assert_exit(
        &airdrop(&["merge", "f", "--out", "m.parquet"], &d),
        0,
        "16 rows",
    );
    assert_exit(&airdrop(&["status", "m.parquet"], &d), 0, "complete: yes");
}

#[test]
fn plot_of_parts_with_a_foreign_schema_exits_2() {
    use airdrop_mc::output::table::{write_parquet, Column, ColumnData};
    let d = fresh_dir("rel-plot-foreign");
    std::fs::create_dir_all(d.join("x")).unwrap();
    let cols = vec![
        Column::new("a", "", ColumnData::F64(vec![Some(1.0), Some(2.0)])),
        Column::new("b", "-", ColumnData::Str(vec![Some("u".into()), None])),
    ];
    write_parquet(&d.join("x").join("part-1.parquet"), &cols, &[]).unwrap();
    let o = airdrop(&["plot", "x", "--out", "charts"], &d);
    assert_exit(&o, 2, "x/part-1.parquet is not a part of a campaign");
    assert!(text(&o).contains("columns: a, b"), "{}", text(&o));
    let drawn = std::fs::read_dir(d.join("charts")).map_or(0, |r| r.count());
    assert_eq!(drawn, 0, "no chart is drawn");
}
