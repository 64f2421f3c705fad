//! `airdrop_mc._native`: the engine's entry points for the Python package. The Python layer
//! (`airdrop_mc/__init__.py`) turns the JSON these return into dicts and the Arrow streams into
//! pyarrow tables or polars frames; everything that computes is here, in the engine's own code,
//! so a value from Python is the value the command line prints.

use std::fs::File;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use arrow_array::{RecordBatch, RecordBatchIterator, RecordBatchReader};
use arrow_pyarrow::{IntoPyArrow, ToPyArrow};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyValueError};
use pyo3::prelude::*;

use airdrop_mc::campaign::listing::list_dir;
use airdrop_mc::campaign::naming::Kind;
use airdrop_mc::campaign::spec::Overrides;
use airdrop_mc::campaign::{run_campaign, CampaignSpec, Options, Physics, Shard};
use airdrop_mc::error::{Error, InputError as EngineInputError};
use airdrop_mc::model::Model;
use airdrop_mc::run::{run as run_one, RunTrace, Workspace};
use airdrop_mc::surrogate::spec::SurrogateSpec;

create_exception!(
    _native,
    InputError,
    PyValueError,
    "Bad input, refused before anything runs or is written: `path` names the field (a dotted \
     scenario path, a campaign key or an argument), `value` what was given and `rule` what it \
     must satisfy; the command line exits with code 2 for the same input."
);

fn input_error(py: Python<'_>, e: &EngineInputError) -> PyErr {
    let err = InputError::new_err(e.to_string());
    let v = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail.
    let _ = v.setattr("path", e.path.as_str());
    let _ = v.setattr("value", e.value.as_str());
    let _ = v.setattr("rule", e.rule.as_str());
    err
}

/// An engine error as the Python exception the CLI's exit code stands for: bad input (exit
/// code 2) raises InputError with its path, value and rule; any other failure OSError with the
/// message and every cause behind it, as the command line prints them.
fn engine_error(py: Python<'_>, e: Error) -> PyErr {
    match e.as_input() {
        Some(input) => input_error(py, &input),
        None => PyOSError::new_err(e.report()),
    }
}

/// One run: the summary as the JSON text of `airdrop simulate --json`, and the trace as a
/// pyarrow RecordBatch when asked.
#[pyfunction]
#[pyo3(signature = (scenario=None, sets=Vec::new(), seed=0, trace=false, trace_every=1))]
fn simulate(
    py: Python<'_>,
    scenario: Option<PathBuf>,
    sets: Vec<String>,
    seed: u64,
    trace: bool,
    trace_every: usize,
) -> PyResult<(String, Option<PyObject>)> {
    if trace_every == 0 {
        return Err(input_error(
            py,
            &EngineInputError::new("trace_every", 0, "must be >= 1"),
        ));
    }
    let sc = airdrop_mc::cli::load_scenario(scenario.as_deref(), &sets)
        .map_err(|e| input_error(py, &e))?;
    let model = Model::build(&sc).map_err(|e| input_error(py, &e))?;
    let (summary, tr) = py.allow_threads(|| {
        let mut ws = Workspace::default();
        let mut tr = trace.then(|| RunTrace::new(trace_every));
        let summary = run_one(&model, seed, &mut ws, tr.as_mut());
        (summary, tr)
    });
    let batch = match tr {
        Some(t) => {
            let b = airdrop_mc::output::trace::run_trace_batch(&t, &sc, seed)
                .map_err(|e| PyOSError::new_err(e.to_string()))?;
            Some(b.to_pyarrow(py)?)
        }
        None => None,
    };
    Ok((summary.to_json().to_string(), batch))
}

/// Run (or resume) a campaign with the GIL released. Ctrl-C stops starting runs; the runs in
/// flight are written, then KeyboardInterrupt is raised (the directory stays resumable).
/// Returns the report as JSON text.
#[pyfunction]
#[pyo3(signature = (spec=None, out=None, threads=None, runs=None, sets=Vec::new(), resume=false, progress=true, dry_run=false))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of `airdrop_mc.run`
fn run(
    py: Python<'_>,
    spec: Option<PathBuf>,
    out: Option<PathBuf>,
    threads: Option<usize>,
    runs: Option<u64>,
    sets: Vec<String>,
    resume: bool,
    progress: bool,
    dry_run: bool,
) -> PyResult<String> {
    let ov = Overrides { runs, set: sets };
    let spec = match &spec {
        Some(p) => CampaignSpec::from_file_with(p, &ov),
        None => CampaignSpec::builtin_with(&ov),
    }
    .and_then(|spec| {
        // The `[surrogate]` training keys, checked before any run (as `airdrop run` does).
        SurrogateSpec::of_campaign(&spec)?;
        Ok(spec)
    })
    .map_err(|e| input_error(py, &e))?;
    if threads == Some(0) {
        return Err(input_error(
            py,
            &EngineInputError::new("threads", 0, "must be >= 1"),
        ));
    }
    let cancel = Arc::new(AtomicBool::new(false));
    let mut opts = Options::new(out.unwrap_or_else(|| spec.default_out_dir()));
    opts.threads = threads;
    opts.shard = Shard::WHOLE;
    opts.resume = resume;
    opts.dry_run = dry_run;
    opts.progress = progress;
    opts.cancel = Some(cancel.clone());

    let worker = std::thread::spawn(move || run_campaign(&spec, &opts, &Physics));
    let mut interrupted: Option<PyErr> = None;
    // Python handles signals on its main thread only: poll for them while the campaign runs.
    while !worker.is_finished() {
        py.allow_threads(|| std::thread::sleep(Duration::from_millis(50)));
        if interrupted.is_none() {
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::SeqCst);
                interrupted = Some(e);
            }
        }
    }
    let result = py
        .allow_threads(|| worker.join())
        .map_err(|_| PyOSError::new_err("the campaign thread panicked"))?;
    let report = result.map_err(|e| engine_error(py, e))?;
    if let Some(e) = interrupted {
        if e.is_instance_of::<PyKeyboardInterrupt>(py) {
            return Err(PyKeyboardInterrupt::new_err(format!(
                "campaign interrupted after {} runs of this call ({} of {} in {}); run it again \
                 with resume=True to finish it",
                report.ran,
                report.manifest.rows,
                report.manifest.shard_runs,
                report.dir.display()
            )));
        }
        return Err(e);
    }
    let json = serde_json::json!({
        "dir": report.dir.display().to_string(),
        "kind": report.kind.as_str(),
        "ran": report.ran,
        "already_done": report.already_done,
        "was_complete": report.was_complete,
        "elapsed_s": report.elapsed.as_secs_f64(),
        "warnings": report.warnings,
        "summary_text": report.render(),
        "manifest": report.manifest,
    });
    Ok(json.to_string())
}

/// Every row of the campaign's result parts in `dir` (file order, each part sorted by run_id),
/// as a pyarrow RecordBatchReader over the Arrow C stream interface: the batches decoded by the
/// engine's Parquet reader are handed over without a copy. The schema carries the first part's
/// file metadata (spec, its hash, versions).
#[pyfunction]
fn read_parts(py: Python<'_>, dir: PathBuf) -> PyResult<PyObject> {
    let listing = list_dir(&dir).map_err(|e| engine_error(py, Error::io("reading", &dir, e)))?;
    let mut parts: Vec<PathBuf> = listing
        .parts
        .iter()
        .filter(|(_, n)| n.kind == Kind::Runs)
        .map(|(p, _)| p.clone())
        .collect();
    if parts.is_empty() {
        // A dry run's directory holds only sampled inputs: read those.
        parts = listing.parts.iter().map(|(p, _)| p.clone()).collect();
    }
    if parts.is_empty() {
        return Err(input_error(
            py,
            &EngineInputError::new(
                "out",
                dir.display(),
                "must be a campaign directory holding part-*.parquet files",
            ),
        ));
    }
    let (schema, batches) = py
        .allow_threads(|| -> airdrop_mc::error::Result<_> {
            let mut schema = None;
            let mut batches: Vec<RecordBatch> = Vec::new();
            for p in &parts {
                let f = File::open(p).map_err(|e| Error::io("reading", p, e))?;
                let b = ParquetRecordBatchReaderBuilder::try_new(f)
                    .map_err(|e| Error::parquet("reading", p, e))?;
                let s = b.schema().clone();
                let first = schema.get_or_insert_with(|| s.clone());
                if first.fields() != s.fields() {
                    return Err(Error::BadCampaign(format!(
                        "{}: its columns differ from the first part's: not one campaign",
                        p.display()
                    )));
                }
                let reading = || format!("reading {}", p.display());
                let reader = b.build().map_err(|e| Error::parquet("reading", p, e))?;
                for batch in reader {
                    let batch = batch.map_err(|e| Error::arrow(reading(), e))?;
                    // One schema for the stream (parts differ only in file metadata, e.g. shard).
                    let batch = RecordBatch::try_new(first.clone(), batch.columns().to_vec())
                        .map_err(|e| Error::arrow(reading(), e))?;
                    batches.push(batch);
                }
            }
            Ok((schema.expect("at least one part"), batches))
        })
        .map_err(|e| engine_error(py, e.refusing_input_as("out")))?;
    let reader = RecordBatchIterator::new(batches.into_iter().map(Ok), schema);
    let reader: Box<dyn RecordBatchReader + Send> = Box::new(reader);
    reader.into_pyarrow(py)
}

/// `airdrop status DIR --json` as JSON text: completeness, failed runs, content hash, and under
/// `summary` the end summary (counts by status, events with both intervals, exact percentiles).
#[pyfunction]
fn status(py: Python<'_>, dir: PathBuf) -> PyResult<String> {
    let j = py
        .allow_threads(|| airdrop_mc::cli::status::status_json(&dir))
        .map_err(|e| engine_error(py, e))?;
    Ok(j.to_string())
}

/// `airdrop compare DIR_A DIR_B --json` as JSON text: the paired difference B - A of every
/// output with its 95 % paired-t interval, and the share of runs whose status sequence changed.
/// Campaigns that do not pair raise InputError naming why.
#[pyfunction]
fn compare(py: Python<'_>, dir_a: PathBuf, dir_b: PathBuf) -> PyResult<String> {
    let j = py
        .allow_threads(|| airdrop_mc::cli::compare::compare_json(&dir_a, &dir_b))
        .map_err(|e| engine_error(py, e))?;
    Ok(j.to_string())
}

/// `airdrop sensitivity DIR --json` as JSON text (default bootstrap replicates and seed).
#[pyfunction]
#[pyo3(signature = (dir, outputs=None, event=None))]
fn sensitivity(
    py: Python<'_>,
    dir: PathBuf,
    outputs: Option<Vec<String>>,
    event: Option<String>,
) -> PyResult<String> {
    let a = py
        .allow_threads(|| {
            airdrop_mc::cli::sensitivity::sensitivity_of(
                &dir,
                outputs.as_deref(),
                event.as_deref(),
                false,
                airdrop_mc::sensitivity::Options::default(),
            )
        })
        .map_err(|e| engine_error(py, e))?;
    serde_json::to_string(&a).map_err(|e| PyOSError::new_err(e.to_string()))
}

/// The engine's version.
#[pyfunction]
fn engine_version() -> &'static str {
    airdrop_mc::campaign::output::ENGINE_VERSION
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(read_parts, m)?)?;
    m.add_function(wrap_pyfunction!(status, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(engine_version, m)?)?;
    Ok(())
}
