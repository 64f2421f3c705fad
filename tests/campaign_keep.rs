//! What a campaign keeps besides the summary row: the phase-1 pitch history (`[surrogate]
//! pitch_history_points`, column `pitch_history_deg`) and the trace of each run (`[output]
//! keep_traces`, `DIR.traces/run-<run_id>.parquet` beside the campaign directory).

mod campaign_common;

use std::path::Path;

use airdrop_mc::campaign::engine::trace_path;
use airdrop_mc::campaign::naming::traces_dir;
use airdrop_mc::campaign::output::{read_cells, Cell};
use airdrop_mc::campaign::{run_campaign, CampaignSpec, Options, Physics, Shard};
use airdrop_mc::model::Model;
use airdrop_mc::pitch_history::resample_onto_tau;
use airdrop_mc::run::{run, RunTrace, Workspace};
use airdrop_mc::surrogate::spec::SurrogateSpec;
use campaign_common::*;

fn pitch_spec_text(name: &str, runs: u64, points: usize) -> String {
    format!(
        "{}\n[surrogate]\npitch_history_points = {points}\n",
        heavy_spec_text(name, runs, "lhs", 5)
    )
}

fn col(names: &[String], n: &str) -> usize {
    names
        .iter()
        .position(|x| x == n)
        .unwrap_or_else(|| panic!("no column {n}"))
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The column holds, for every run that ran phase 1, exactly the resampling of the pitch of an
/// ordinary single-run trace at every step (a second path to the same samples: the trace hook
/// of `simulate --trace`, not the campaign's recorder), so it is bit-equal; its ends are the
/// first and last traced pitch; and no point exceeds the summary's max |pitch| (interpolation
/// between samples cannot leave their range, and max_pitch_deg is taken over the same samples).
#[test]
fn pitch_history_is_phase_one_pitch_on_the_tau_grid() {
    let points = 24;
    let s = spec(&pitch_spec_text("keep-pitch", 12, points));
    let dir = fresh_dir("keep-pitch");
    run_campaign(&s, &Options::new(&dir), &Physics).unwrap();
    let (names, rows) = read_dir_table(&dir);
    let hist = col(&names, "pitch_history_deg");
    let maxp = col(&names, "max_pitch_deg");
    let sampler = s.sampler();
    let mut checked = 0;
    for r in &rows {
        let Cell::I64(id) = r[0] else { panic!() };
        let Cell::ListF64(h) = &r[hist] else {
            panic!("run {id}: {:?}", r[hist])
        };
        let mut inputs = Vec::new();
        sampler.inputs(id as u64, &mut inputs);
        let scenario = s.scenario_for(&inputs).unwrap();
        let model = Model::build(&scenario).unwrap();
        let mut tr = RunTrace::new(1);
        run(
            &model,
            sampler.run_seed(id as u64),
            &mut Workspace::default(),
            Some(&mut tr),
        );
        let t: Vec<f64> = tr.extraction.rows.iter().map(|r| r.t_s).collect();
        let p: Vec<f64> = tr.extraction.rows.iter().map(|r| r.theta_deg).collect();
        let mut want = Vec::new();
        assert!(resample_onto_tau(
            &t,
            &p,
            *t.last().unwrap(),
            points,
            &mut want
        ));
        assert_eq!(h, &bits(&want), "run {id}");
        assert_eq!(
            h[0],
            p[0].to_bits(),
            "run {id}: starts at the initial pitch"
        );
        assert_eq!(
            h[points - 1],
            p.last().unwrap().to_bits(),
            "run {id}: ends at t_end"
        );
        let max = r[maxp].f64().unwrap();
        assert!(
            h.iter().all(|b| f64::from_bits(*b).abs() <= max),
            "run {id}: a point above max_pitch_deg {max}"
        );
        checked += 1;
    }
    assert_eq!(checked, 12);
    // The surrogate reads the directory as written (Int64 run_id, the list column, the spec).
    let ds = airdrop_mc::surrogate::data::load_campaign(&dir, None).unwrap();
    assert_eq!(ds.pitch_points(), points);
    assert_eq!(ds.spec.pitch_history_points, Some(points));
    assert!(ds.len() >= 10, "{} ok rows", ds.len());
}

/// With the list column, rows are still bit-identical for 1 and 2 threads, 3 shards, and a
/// campaign resumed after its first shard of 2 (the recorder is per thread and reset per run).
#[test]
fn pitch_history_rows_identical_across_threads_shards_resume() {
    let s = spec(&pitch_spec_text("keep-det", 10, 8));
    let mut hashes = Vec::new();
    for (tag, threads, shards) in [("1t", 1, 1), ("2t", 2, 1), ("3s", 2, 3)] {
        let dir = fresh_dir(&format!("keep-det-{tag}"));
        for k in 1..=shards {
            let mut o = Options::new(&dir);
            o.threads = Some(threads);
            o.shard = Shard { k, n: shards };
            run_campaign(&s, &o, &Physics).unwrap();
        }
        hashes.push(table_hash(&dir));
    }
    // A directory holds one shard count: the second shard of 2 completes it, and a resume of
    // the first finds its 5 runs done.
    let dir = fresh_dir("keep-det-resume");
    let mut o = Options::new(&dir);
    o.shard = Shard { k: 1, n: 2 };
    run_campaign(&s, &o, &Physics).unwrap();
    let mut o = Options::new(&dir);
    o.shard = Shard { k: 2, n: 2 };
    o.resume = true;
    run_campaign(&s, &o, &Physics).unwrap();
    let mut o = Options::new(&dir);
    o.shard = Shard { k: 1, n: 2 };
    o.resume = true;
    let r = run_campaign(&s, &o, &Physics).unwrap();
    assert_eq!(r.already_done, 5);
    hashes.push(table_hash(&dir));
    let (names, rows) = read_dir_table(&dir);
    let h = col(&names, "pitch_history_deg");
    assert!(rows
        .iter()
        .all(|r| matches!(&r[h], Cell::ListF64(v) if v.len() == 8)));
    for w in hashes.windows(2) {
        assert_eq!(w[0], w[1]);
    }
}

fn grid_text(name: &str, every: u64) -> String {
    format!(
        "[campaign]\nname = \"{name}\"\nseed = 3\nsampler = \"grid\"\nscenario = \"{}\"\n\
         [output]\nrows_per_part = 2\nkeep_traces = true\ntrace_every_steps = {every}\n\
         [dispersion]\n\"extraction.traction_ratio\" = {{ dist = \"linspace\", start = 0.4, stop = 2.0, num = 3 }}\n",
        campaigns_dir().join("heavy-cargo.toml").display()
    )
}

fn trace_cells(p: &Path) -> Vec<Vec<Cell>> {
    read_cells(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .1
}

/// Every run's trace is written, and it is the `simulate --trace` trace of that run at the same
/// decimation (the campaign traces phase 1 at every step and decimates afterwards: a different
/// path to the rows of the trace hook, so equal cells check the decimation).
#[test]
fn traces_are_kept_per_run_as_simulate_writes_them() {
    let every = 7;
    let s = spec(&grid_text("keep-traces", every));
    let dir = fresh_dir("keep-traces");
    run_campaign(&s, &Options::new(&dir), &Physics).unwrap();
    let sampler = s.sampler();
    for id in 0..3u64 {
        let got = trace_path(&dir, id);
        assert!(got.is_file(), "{}", got.display());
        let mut inputs = Vec::new();
        sampler.inputs(id, &mut inputs);
        let scenario = s.scenario_for(&inputs).unwrap();
        let model = Model::build(&scenario).unwrap();
        let mut tr = RunTrace::new(every as usize);
        run(
            &model,
            sampler.run_seed(id),
            &mut Workspace::default(),
            Some(&mut tr),
        );
        let want = dir.join(format!("want-{id}.trace"));
        let names: Vec<String> = scenario
            .payload
            .danger_points
            .iter()
            .map(|d| d.name.clone())
            .collect();
        airdrop_mc::output::trace::write_trace(&want, &tr, &names, &[]).unwrap();
        assert_eq!(trace_cells(&got), trace_cells(&want), "run {id}");
        std::fs::remove_file(&want).unwrap();
        let md = airdrop_mc::campaign::output::read_metadata(&got).unwrap();
        assert_eq!(md["airdrop.scenario"], scenario.to_toml_string());
        assert_eq!(md["airdrop.run_id"], id.to_string());
    }
}

/// `airdrop plot DIR` on a tiny grid campaign with traces draws the sweep family charts.
#[test]
fn plot_draws_the_sweep_charts_of_kept_traces() {
    let s = spec(&grid_text("keep-plot", 10));
    let dir = fresh_dir("keep-plot");
    run_campaign(&s, &Options::new(&dir), &Physics).unwrap();
    let out = fresh_dir("keep-plot-charts");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_airdrop"))
        .args([
            "plot",
            dir.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    for chart in ["sweep_pitch", "sweep_phase_plane", "sweep_cg"] {
        assert!(
            files
                .iter()
                .any(|f| f.starts_with(chart) && f.ends_with(".png")),
            "no {chart} in {files:?}\n{}",
            String::from_utf8_lossy(&st.stdout)
        );
    }
}

/// Resume removes a killed worker's temporary trace of this shard and leaves no half trace
/// visible; a run whose trace was written but whose part was not is run again and its trace
/// rewritten with the same cells.
#[test]
fn resume_leaves_no_half_trace() {
    let s = spec(&grid_text("keep-resume", 10));
    let dir = fresh_dir("keep-resume");
    // One thread, so that rows reach the writer in run order and the second part holds run 2
    // alone. (With one run per rayon job, two threads could deliver runs 1 and 2 before run 0:
    // the part named after run 1 then held both, and removing it left 1 run done, not 2; the
    // test failed that way once in CI.)
    let mut first = Options::new(&dir);
    first.threads = Some(1);
    run_campaign(&s, &first, &Physics).unwrap();
    let before: Vec<_> = (0..3)
        .map(|id| trace_cells(&trace_path(&dir, id)))
        .collect();
    // As if killed: the part holding runs 2.. is gone, run 2's trace is half-written.
    let parts = parquet_files(&dir);
    assert_eq!(parts.len(), 2);
    std::fs::remove_file(dir.join(&parts[1])).unwrap();
    let tmp = traces_dir(&dir).join(".run-2.parquet.tmp-4242");
    std::fs::write(&tmp, b"half a file").unwrap();
    let mut o = Options::new(&dir);
    o.resume = true;
    let r = run_campaign(&s, &o, &Physics).unwrap();
    assert_eq!((r.already_done, r.ran), (2, 1));
    assert!(!tmp.exists(), "the temporary trace is removed");
    let left: Vec<String> = std::fs::read_dir(traces_dir(&dir))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(left.len(), 3, "{left:?}");
    for (id, b) in before.iter().enumerate() {
        assert_eq!(&trace_cells(&trace_path(&dir, id as u64)), b, "run {id}");
    }
}

/// Kept traces live beside the campaign directory, so that the directory stays one dataset by
/// the strictest reader's rule (polars reads every non-empty file below it, hidden or not, and
/// needs one extension and one schema): every non-empty file below DIR is a `.parquet` file with
/// the parts' columns, and the traces are all in `DIR.traces/`.
#[test]
fn kept_traces_leave_the_directory_one_dataset() {
    let s = spec(&grid_text("keep-dataset", 10));
    let dir = fresh_dir("keep-dataset");
    run_campaign(&s, &Options::new(&dir), &Physics).unwrap();
    let parts = parquet_files(&dir);
    let want = airdrop_mc::campaign::output::column_names(&dir.join(&parts[0])).unwrap();
    let mut stack = vec![dir.clone()];
    let mut files = 0;
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if std::fs::metadata(&p).unwrap().len() > 0 {
                let name = p.file_name().unwrap().to_string_lossy().to_string();
                assert!(name.ends_with(".parquet"), "{}", p.display());
                let cols = airdrop_mc::campaign::output::column_names(&p).unwrap();
                assert_eq!(cols, want, "{}", p.display());
                files += 1;
            }
        }
    }
    assert_eq!(files, parts.len() + 1, "the parts and the manifest");
    let traces = traces_dir(&dir);
    assert_eq!(
        traces.file_name().unwrap().to_string_lossy(),
        "keep-dataset.traces"
    );
    for id in 0..3 {
        assert_eq!(
            trace_path(&dir, id),
            traces.join(format!("run-{id}.parquet"))
        );
        assert!(trace_path(&dir, id).is_file());
    }
}

/// The options are checked: a decimation without traces, a zero decimation, an unknown
/// `[surrogate]` key (named, by the surrogate's check that `airdrop run` makes before any run),
/// a pitch history of fewer than 2 points (by the campaign). The pitch history is part of the
/// rows, so it changes the spec hash; keeping traces does not.
#[test]
fn options_are_checked_and_hashed() {
    let base = heavy_spec_text("keep-opts", 4, "random", 5);
    let parse = |extra: &str| {
        CampaignSpec::parse(&format!("{base}{extra}"), "test", Some(&campaigns_dir()))
    };
    let e = parse("").unwrap();
    let cases = [
        (
            base.replace(
                "rows_per_part = 5",
                "rows_per_part = 5\ntrace_every_steps = 3",
            ),
            "output.trace_every_steps",
            "keep_traces",
        ),
        (
            base.replace(
                "rows_per_part = 5",
                "rows_per_part = 5\nkeep_traces = true\ntrace_every_steps = 0",
            ),
            "output.trace_every_steps",
            "[1, 1000000]",
        ),
        (
            format!("{base}[surrogate]\npitch_history_pts = 8\n"),
            "surrogate",
            "unknown field",
        ),
        (
            format!("{base}[surrogate]\npitch_history_points = 1\n"),
            "surrogate.pitch_history_points",
            "[2, 10000]",
        ),
    ];
    for (text, path, rule) in cases {
        let err = CampaignSpec::parse(&text, "test", Some(&campaigns_dir()))
            .and_then(|s| SurrogateSpec::of_campaign(&s))
            .unwrap_err();
        assert!(err.path.contains(path), "{text}: {err}");
        assert!(err.rule.contains(rule), "{text}: {err}");
    }
    let p = parse("[surrogate]\npitch_history_points = 8\n").unwrap();
    assert_ne!(p.hash, e.hash);
    let bins =
        parse("[surrogate]\npitch_history_points = 8\ntraction_ratio_bins = [0.1, 1.0, 4.0]\n")
            .unwrap();
    assert_eq!(bins.hash, p.hash, "training keys do not change the rows");
    let t = CampaignSpec::parse(
        &base.replace("rows_per_part = 5", "rows_per_part = 5\nkeep_traces = true"),
        "test",
        Some(&campaigns_dir()),
    )
    .unwrap();
    assert_eq!(t.hash, e.hash);
    assert_eq!(t.output.trace_every_steps, Some(10));
}

/// `airdrop rerun` reproduces the pitch-history cell, and notices when the recorded history
/// differs (one point changed in the part: a check that can fail).
#[test]
fn rerun_reproduces_the_pitch_history() {
    let s = spec(&pitch_spec_text("keep-rerun", 4, 12));
    let dir = fresh_dir("keep-rerun");
    run_campaign(&s, &Options::new(&dir), &Physics).unwrap();
    let rerun = |id: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_airdrop"))
            .args(["rerun", dir.to_str().unwrap(), id])
            .output()
            .unwrap()
    };
    let o = rerun("1");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("identical to the recorded row"), "{err}");
    let part = dir.join(&parquet_files(&dir)[0]);
    let sampler = s.sampler();
    let mut rows: Vec<airdrop_mc::campaign::Row> =
        airdrop_mc::campaign::output::read_run_ids(&part)
            .unwrap()
            .into_iter()
            .map(|id| {
                airdrop_mc::campaign::engine::evaluate_row(
                    &s,
                    &sampler,
                    &Physics,
                    id,
                    airdrop_mc::campaign::Kind::Runs,
                )
            })
            .collect();
    for r in rows.iter_mut().filter(|r| r.run_id == 1) {
        assert_eq!(r.pitch_history_deg.len(), 12);
        r.pitch_history_deg[5] += 1e-9;
    }
    std::fs::remove_file(&part).unwrap();
    airdrop_mc::campaign::output::write_part(
        &dir,
        &s,
        airdrop_mc::campaign::Kind::Runs,
        Shard::WHOLE,
        &mut rows,
    )
    .unwrap();
    let o = rerun("1");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("pitch_history_deg"), "{err}");
}
