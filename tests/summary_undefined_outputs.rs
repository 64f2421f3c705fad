//! Outputs that a run's status leaves undefined are null, never a number: a stuck payload has no
//! maximum pitch of 0 deg to enter the percentiles, a run whose line never stretched no peak
//! tension. The rule per field (its meaning text in `SUMMARY_FIELDS` says the same):
//! - `status` is always set; `error` is null exactly when the status is ok;
//! - `status_sequence` and its times: set whenever phase 1 ran, whatever its end;
//! - the other phase-1 fields: set only when phase 1 ended ok (not for `no_exit` or a phase-1
//!   `diverged`), and never for a scenario without phase 1;
//! - phase-2 fields: set only when the status is ok.
//!
//! Every field of `SUMMARY_FIELDS` must be classified here, so a new field cannot slip by.

use airdrop_mc::campaign::engine::failed_summary;
use airdrop_mc::model::extraction::{self, ExtractionWorkspace};
use airdrop_mc::model::Model;
use airdrop_mc::run::{self, RunStatus, Workspace};
use airdrop_mc::scenario::{paths, Scenario};
use airdrop_mc::summary::{FieldValue, Summary, SUMMARY_FIELDS};

const PHASE1_SEQUENCE: [&str; 2] = ["status_sequence", "status_change_times_s"];
const PHASE1_VALUES: [&str; 8] = [
    "departure_time_s",
    "max_pitch_deg",
    "pitch_at_departure_deg",
    "max_pitch_rate_dps",
    "exit_velocity_mps",
    "danger_clearance_m",
    "danger_point",
    "danger_time_s",
];
const PHASE2: [&str; 7] = [
    "line_stretch_time_s",
    "peak_line_tension_n",
    "tension_margin",
    "peak_line_overload_g",
    "peak_payload_overload_g",
    "line_sail_index",
    "line_sail",
];

/// How far a run got.
#[derive(Clone, Copy, Debug)]
struct Reached {
    phase1_ran: bool,
    phase1_ok: bool,
    ok: bool,
}

const fn reached(phase1_ran: bool, phase1_ok: bool, ok: bool) -> Reached {
    Reached {
        phase1_ran,
        phase1_ok,
        ok,
    }
}

/// Whether `field` must be set for a run that reached `r`.
fn defined(field: &str, r: Reached) -> bool {
    match field {
        "status" => true,
        "error" => !r.ok,
        f if PHASE1_SEQUENCE.contains(&f) => r.phase1_ran,
        f if PHASE1_VALUES.contains(&f) => r.phase1_ok,
        f if PHASE2.contains(&f) => r.ok,
        // Set only by an [analytic] scenario (tests/analytic_scenarios.rs), which has neither
        // phase; every run here is a drop.
        "analytic_y" => false,
        f => panic!("summary field {f} is not classified by this test"),
    }
}

fn is_set(v: &FieldValue) -> bool {
    match v {
        FieldValue::F64(x) => x.is_some(),
        FieldValue::Bool(x) => x.is_some(),
        FieldValue::Str(x) => x.is_some(),
        FieldValue::Status(_) => true,
        FieldValue::ListF64(x) => !x.is_empty(),
    }
}

fn check(tag: &str, s: &Summary, r: Reached) {
    for (f, v) in SUMMARY_FIELDS.iter().zip(s.values()) {
        assert_eq!(
            is_set(&v),
            defined(f.name, r),
            "{tag}: {} is {v:?} (status {:?})",
            f.name,
            s.status
        );
    }
}

fn run_with(base: Scenario, edits: &[(&str, f64)]) -> Summary {
    let mut s = base;
    for (p, v) in edits {
        s = paths::set_f64(&s, p, *v).unwrap();
    }
    let m = Model::build(&s).unwrap();
    run::run(&m, 7, &mut Workspace::default(), None)
}

#[test]
fn every_field_is_classified_and_its_meaning_states_when_it_is_null() {
    let all = reached(true, true, true);
    for f in SUMMARY_FIELDS {
        defined(f.name, all);
        if f.name != "status" {
            assert!(
                f.meaning.to_lowercase().contains("null")
                    || f.meaning.to_lowercase().contains("empty"),
                "{}: its meaning does not say when it is null",
                f.name
            );
        }
    }
}

#[test]
fn ok_run_sets_every_field() {
    let s = run_with(
        Scenario::heavy_cargo(),
        &[("extraction.traction_ratio", 0.6)],
    );
    assert_eq!(s.status, RunStatus::Ok);
    check("ok", &s, reached(true, true, true));
}

/// K = 0.1 <= static friction: the payload never moves. Its pitch stays 0 and its danger
/// points at their initial clearance, which are no extraction's values: null.
#[test]
fn no_exit_run_has_only_its_status_sequence() {
    let s = run_with(
        Scenario::heavy_cargo(),
        &[("extraction.traction_ratio", 0.1)],
    );
    assert_eq!(s.status, RunStatus::NoExit);
    assert_eq!(s.status_sequence.as_deref(), Some("FLAT_FLOOR"));
    assert_eq!(s.max_pitch_deg, None);
    check("no_exit", &s, reached(true, false, false));
}

/// A phase-2 time limit too short for the line to stretch: phase 1 is complete and keeps its
/// values, phase 2 has none.
#[test]
fn no_stretch_run_keeps_phase_1_only() {
    let s = run_with(
        Scenario::heavy_cargo(),
        &[
            ("extraction.traction_ratio", 0.6),
            ("solver.line_time_limit_s", 0.01),
        ],
    );
    assert_eq!(s.status, RunStatus::NoStretch, "{:?}", s.error);
    check("no_stretch", &s, reached(true, true, false));
}

/// A non-finite state in phase 1 ends it as diverged: the extrema so far are of a truncated
/// phase, null.
#[test]
fn diverged_phase_1_has_only_its_status_sequence() {
    let m = Model::build(&Scenario::heavy_cargo()).unwrap();
    let mut ex = m.extraction.clone().unwrap();
    ex.candidates.clear(); // no contact: free flight
    ex.initial_u = [f64::NAN, 0.0, 0.0];
    let out = extraction::simulate(
        &ex,
        &m.env.wind_field(0),
        &mut ExtractionWorkspace::default(),
        None,
    );
    assert_eq!(out.status, RunStatus::Diverged);
    let mut s = Summary {
        status: out.status,
        error: out.error.clone(),
        ..Summary::default()
    };
    out.fill_summary(&mut s);
    check("diverged in phase 1", &s, reached(true, false, false));
}

#[test]
fn failed_run_and_free_deployment() {
    check(
        "failed",
        &failed_summary("refused".into()),
        reached(false, false, false),
    );
    let s = run_with(Scenario::missile_line_sail(), &[]);
    assert_eq!(s.status, RunStatus::Ok);
    check("missile (no phase 1)", &s, reached(false, false, true));
}
