//! The traction-ratio sweep of the seed paper (0.1 <= K <= 4.0) on the reference scenario, and
//! the step study that sets `solver.dt_s`.

mod phase1_common;

use phase1_common::{build, run_plain};

use airdrop_mc::campaign::CampaignSpec;
use airdrop_mc::model::extraction::{self, ExtractionOutcome};
use airdrop_mc::model::Model;
use airdrop_mc::run::RunStatus;
use airdrop_mc::scenario::paths;

fn table_row(k: f64, o: &ExtractionOutcome) -> String {
    let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3}"));
    format!(
        "| {k} | {} | {} | {} | {} | {} | {:.1} | {} |",
        o.status.as_str(),
        airdrop_mc::outcome::Phase1Status::sequence_name(&o.status_sequence),
        o.status_change_times_s
            .iter()
            .map(|t| format!("{t:.3}"))
            .collect::<Vec<_>>()
            .join(", "),
        f(o.departure_time_s),
        f(o.exit_velocity_mps),
        o.max_pitch_deg,
        f(o.danger_clearance_m),
    )
}

/// K from 0.1 to 4.0: no run diverges; each run departs (CLEAR, then 0.2 s more) or is
/// no_exit with a reason. A finer sweep (every 0.05) looks for trouble between the table's
/// values, where statuses can last microseconds.
#[test]
fn traction_ratio_sweep_never_diverges() {
    let table = [0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0];
    println!("| K | status | status sequence | status change times (s) | departure (s) | exit speed (m/s) | max pitch (deg) | danger clearance (m) |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    let mut ks: Vec<f64> = table.to_vec();
    ks.extend((2..=80).map(|i| i as f64 * 0.05));
    for (i, &k) in ks.iter().enumerate() {
        let (m, _) = build(&[("extraction.traction_ratio", k)]);
        let o = run_plain(&m);
        if i < table.len() || std::env::var("PHASE1_SWEEP_ALL").is_ok() {
            println!("{}", table_row(k, &o));
        }
        match o.status {
            RunStatus::Ok => {
                assert_eq!(
                    o.status_sequence.last().map(|s| s.as_str()),
                    Some("CLEAR"),
                    "K = {k}"
                );
                let tc = o.clear_time_s.expect("clear time");
                assert!(
                    (o.end_time_s - tc - 0.2).abs() < 1e-9,
                    "K = {k}: ends 0.2 s after CLEAR"
                );
                assert!(o.departure_time_s.unwrap() <= tc, "K = {k}");
                assert!(o.handover.is_some());
            }
            RunStatus::NoExit => {
                assert!(
                    o.error.as_deref().is_some_and(|e| !e.is_empty()),
                    "K = {k}: reason"
                );
                // Only a pull at or below the static friction may keep the payload aboard.
                assert!(k <= m.static_friction, "K = {k}: no_exit: {:?}", o.error);
            }
            other => panic!("K = {k}: {other:?}: {:?}", o.error),
        }
        // Times of the statuses increase (a status may last microseconds, never less than 0).
        assert!(
            o.status_change_times_s.windows(2).all(|w| w[1] >= w[0]),
            "K = {k}"
        );
        assert_eq!(o.status_change_times_s.len(), o.status_sequence.len());
    }
}

fn compare_fields(a: &ExtractionOutcome, b: &ExtractionOutcome) -> f64 {
    let pairs = [
        (a.departure_time_s, b.departure_time_s),
        (a.exit_velocity_mps, b.exit_velocity_mps),
        (Some(a.max_pitch_deg), Some(b.max_pitch_deg)),
        (a.pitch_at_departure_deg, b.pitch_at_departure_deg),
        (Some(a.max_pitch_rate_dps), Some(b.max_pitch_rate_dps)),
        (a.danger_clearance_m, b.danger_clearance_m),
    ];
    let mut worst: f64 = 0.0;
    for (i, (x, y)) in pairs.into_iter().enumerate() {
        let (x, y) = (x.unwrap(), y.unwrap());
        let d = (x - y).abs() / y.abs().max(1e-12);
        if d > 1e-3 {
            println!("  field {i}: {x} vs {y}");
        }
        worst = worst.max(d);
    }
    assert_eq!(a.status_sequence, b.status_sequence);
    for (x, y) in a.status_change_times_s.iter().zip(&b.status_change_times_s) {
        worst = worst.max((x - y).abs() / y.abs().max(1e-3));
    }
    worst
}

/// Phase 1 of draw `id` of the built-in dispersion campaign at step `dt` (with its wind).
fn dispersed_phase1(spec: &CampaignSpec, id: u64, dt: f64) -> ExtractionOutcome {
    let sampler = spec.sampler();
    let mut inputs = Vec::new();
    sampler.inputs(id, &mut inputs);
    let s = spec.scenario_for(&inputs).expect("a valid draw");
    let s = paths::set_f64(&s, "solver.dt_s", dt).unwrap();
    let m = Model::build(&s).expect("model");
    let wind = m.env.wind_field(sampler.run_seed(id));
    let mut ws = extraction::ExtractionWorkspace::default();
    extraction::simulate(m.extraction.as_ref().unwrap(), &wind, &mut ws, None)
}

/// Step study: the summary at the shipped step agrees with a run at half the step to 1 %
/// (the model's (docs/model.md) rule), for the reference K and across the sweep's table.
#[test]
fn shipped_step_is_within_one_percent_of_half_the_step() {
    let (m0, _) = build(&[]);
    let dt = m0.dt_s;
    for k in [0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0] {
        let (m, _) = build(&[("extraction.traction_ratio", k)]);
        let (mh, _) = build(&[("extraction.traction_ratio", k), ("solver.dt_s", dt / 2.0)]);
        let worst = compare_fields(&run_plain(&m), &run_plain(&mh));
        println!("K = {k}: dt = {dt} vs dt/2: largest relative difference {worst:.2e}");
        assert!(worst < 0.01, "K = {k}: {worst}");
    }
}

/// The study behind the choice (printed with --nocapture): for each step, the largest relative
/// difference of the summary between dt and dt/2 over the sweep's table of K. A study, not a
/// check (198 runs; the check at the chosen step is the test above): run it with `--ignored`.
#[test]
#[ignore]
fn step_study_table() {
    for dt in [
        2e-1, 1.5e-1, 1e-1, 7.5e-2, 5e-2, 4e-2, 2e-2, 1e-2, 5e-3, 2e-3, 1e-3,
    ] {
        let mut worst: f64 = 0.0;
        let mut worst_k = 0.0;
        let mut mismatch = Vec::new();
        for k in [0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0] {
            let (m, _) = build(&[("extraction.traction_ratio", k), ("solver.dt_s", dt)]);
            let (mh, _) = build(&[("extraction.traction_ratio", k), ("solver.dt_s", dt / 2.0)]);
            let (a, b) = (run_plain(&m), run_plain(&mh));
            if a.status_sequence != b.status_sequence {
                mismatch.push(k);
                continue;
            }
            let w = compare_fields(&a, &b);
            if k == 0.2 {
                println!("dt = {dt}: reference K = 0.2: {w:.2e}");
            }
            if w > worst {
                worst = w;
                worst_k = k;
            }
        }
        println!("dt = {dt}: largest over K {worst:.2e} (K = {worst_k}); sequences differ at K = {mismatch:?}");
    }
}

/// The leading support unloads at t = 0 when the inertia moment about the trailing corner
/// beats the weight's: lambda_L = m g (1 - cg) - m (K - mu) g H / (2 L) < 0, i.e.
/// K > mu + 2 L (1 - cg) / H = 0.1 + 2 * 5.4 * 0.533 / 2.2 = 2.7165. (The pull and the friction
/// act along the floor line through the trailing corner: no moment about it.)
#[test]
fn heel_from_the_start_above_the_analytic_traction_ratio() {
    let k_crit = 0.1 + 2.0 * 5.4 * (1.0 - 0.467) / 2.2;
    for (k, first) in [(k_crit - 1e-3, "FLAT_FLOOR"), (k_crit + 1e-3, "HEEL")] {
        let (m, _) = build(&[
            ("extraction.traction_ratio", k),
            ("solver.time_limit_s", 0.01),
        ]);
        let o = run_plain(&m);
        assert_eq!(o.status_sequence[0].as_str(), first, "K = {k}");
    }
}

/// The study behind the dispersion check (printed with --nocapture): per step, the draws whose
/// status sequence differs from half the step, and the largest relative difference otherwise.
#[test]
#[ignore]
fn step_study_over_the_dispersion() {
    let spec = CampaignSpec::builtin().expect("built-in campaign");
    for dt in [
        2e-1, 1.5e-1, 1e-1, 7.5e-2, 5e-2, 4e-2, 2e-2, 1e-2, 5e-3, 2e-3, 1e-3,
    ] {
        let (mut worst, mut worst_id, mut differ) = (0.0f64, 0, Vec::new());
        let mut diverged = Vec::new();
        for id in 0..400u64 {
            let (a, b) = (
                dispersed_phase1(&spec, id, dt),
                dispersed_phase1(&spec, id, 0.5 * dt),
            );
            if a.status == RunStatus::Diverged {
                diverged.push(id);
            }
            if a.status != b.status || a.status_sequence != b.status_sequence {
                println!(
                    "  draw {id}: {:?} / {:?}; exit {:?} / {:?} m/s, clearance {:?} / {:?} m, max pitch {} / {} deg, departure {:?} / {:?} s, times {:?} / {:?}",
                    a.status, b.status, a.exit_velocity_mps, b.exit_velocity_mps, a.danger_clearance_m, b.danger_clearance_m,
                    a.max_pitch_deg, b.max_pitch_deg, a.departure_time_s, b.departure_time_s, a.status_change_times_s, b.status_change_times_s
                );
                differ.push((
                    id,
                    airdrop_mc::outcome::Phase1Status::sequence_name(&a.status_sequence),
                    airdrop_mc::outcome::Phase1Status::sequence_name(&b.status_sequence),
                ));
                continue;
            }
            if a.status != RunStatus::Ok {
                continue;
            }
            let w = compare_fields(&a, &b);
            if w > worst {
                (worst, worst_id) = (w, id);
            }
        }
        println!("dt = {dt}: diverged {diverged:?}; largest {worst:.2e} (draw {worst_id}); sequences differ in {} draws: {:?}", differ.len(), &differ[..differ.len().min(3)]);
    }
}

/// The same rule over the dispersion the default campaign samples (traction ratio 0.1-1,
/// friction, CG, gust and random wind): for the first `N` draws of the built-in heavy-cargo
/// dispersion, phase 1 at the shipped step against half of it. Every draw ends the same way
/// (no draw diverges at either step: before the missed-touch check, 3 of 400 draws failed
/// as Zeno at 0.01-0.02 s, see docs/model.md), and every draw with the same status sequence
/// has every summary field within 1%. A sequence may differ by a grazing HEEL of a few ns
/// as the payload clears the sill (an impact the grid resolves or not; 3 of 400 draws at
/// 0.02 s, changing the exit speed by < 0.1% and the later maximum pitch by up to 5%): at
/// most 3 of the `N` here (2.5%, three times the rate measured on 400 draws).
#[test]
fn shipped_step_is_within_one_percent_of_half_the_step_over_the_dispersion() {
    const N: u64 = 120;
    let spec = CampaignSpec::builtin().expect("built-in campaign");
    let (mut worst, mut worst_id, mut exits, mut grazes) = (0.0f64, 0, 0, Vec::new());
    for id in 0..N {
        let dt = spec.base.solver.dt_s;
        let (a, b) = (
            dispersed_phase1(&spec, id, dt),
            dispersed_phase1(&spec, id, 0.5 * dt),
        );
        assert_eq!(
            a.status, b.status,
            "draw {id}: {:?} / {:?}",
            a.error, b.error
        );
        assert_ne!(a.status, RunStatus::Diverged, "draw {id}: {:?}", a.error);
        if a.status != RunStatus::Ok {
            continue;
        }
        exits += 1;
        if a.status_sequence != b.status_sequence {
            let (long, short) = if a.status_sequence.len() > b.status_sequence.len() {
                (&a, &b)
            } else {
                (&b, &a)
            };
            // Only a grazing HEEL just before CLEAR may differ.
            let mut without = long.status_sequence.clone();
            let at = without.len() - 2;
            assert_eq!(without.remove(at).as_str(), "HEEL", "draw {id}");
            assert_eq!(without, short.status_sequence, "draw {id}");
            let times = &long.status_change_times_s;
            assert!(times[at + 1] - times[at] < 1e-6, "draw {id}: {times:?}");
            let dv = (a.exit_velocity_mps.unwrap() - b.exit_velocity_mps.unwrap()).abs();
            assert!(dv < 1e-3 * b.exit_velocity_mps.unwrap(), "draw {id}");
            grazes.push(id);
            continue;
        }
        let w = compare_fields(&a, &b);
        if w > worst {
            (worst, worst_id) = (w, id);
        }
    }
    println!("{exits} of {N} draws leave the bay; largest relative difference {worst:.2e} (draw {worst_id}); grazing HEEL resolved at one step only: {grazes:?}");
    assert!(exits > N / 2, "{exits}");
    assert!(grazes.len() <= 3, "{grazes:?}");
    assert!(worst < 0.01, "draw {worst_id}: {worst}");
}

/// Regression: three draws of the default dispersion (pinned below with their run seeds, the
/// wind's) failed as Zeno at steps of 0.01-0.02 s. In HEEL on the ramp the leading corner
/// dropped onto the ramp ~0.1 m before the sill and passed the sill inside one step; its gap
/// counts only over the ramp, so both step ends saw it positive (out of range at the end) and
/// the touch was missed. The payload then entered with the sill vertex 1.4 cm inside its bottom
/// face, and the event at the step boundary fired forever. `Dyn::missed_touch` locates such
/// touches.
#[test]
fn corner_lands_on_the_ramp_and_passes_the_sill_within_one_step() {
    const PATHS: [&str; 9] = [
        "bay.friction",
        "bay.static_friction",
        "extraction.traction_ratio",
        "line.ea_n",
        "payload.cg_factor",
        "wind.gust_band_top_m",
        "wind.gust_direction_deg",
        "wind.gust_max_mps",
        "wind.random_max_mps",
    ];
    let draws: [(u64, [f64; 9]); 3] = [
        (
            8570806283522671896,
            [
                0.07868089125213024,
                0.1242995647765231,
                0.9493639752116602,
                16623.971986020493,
                0.4861336245582962,
                1200.0,
                237.4962938135268,
                5.201219155585889,
                0.25598493767856256,
            ],
        ),
        (
            15561474027732528884,
            [
                0.08035894831845408,
                0.11546889084121892,
                0.8675845110382002,
                15255.349294433197,
                0.48776027148005113,
                1200.0,
                356.6197850578263,
                0.6505769185008892,
                0.5748074465189975,
            ],
        ),
        (
            8920803809164135112,
            [
                0.09965570194986381,
                0.12943950980871838,
                0.9025691686756174,
                15589.801265577693,
                0.4721958975843258,
                1200.0,
                53.88125764878074,
                0.9222196581365514,
                0.8747638099903409,
            ],
        ),
    ];
    for (seed, values) in draws {
        let edits: Vec<(&str, f64)> = PATHS.iter().copied().zip(values).collect();
        for dt in [0.01, 0.02] {
            let mut e = edits.clone();
            e.push(("solver.dt_s", dt));
            let s = phase1_common::scenario(&e);
            let m = Model::build(&s).expect("model");
            let wind = m.env.wind_field(seed);
            let mut ws = extraction::ExtractionWorkspace::default();
            let o = extraction::simulate(m.extraction.as_ref().unwrap(), &wind, &mut ws, None);
            let tag = format!("K = {}, dt {dt}", values[2]);
            assert_eq!(o.status, RunStatus::Ok, "{tag}: {:?}", o.error);
            assert!(
                o.status_sequence.iter().any(|s| s.as_str() == "FLAT_RAMP"),
                "{tag}: {:?}",
                o.status_sequence
            );
        }
    }
}
