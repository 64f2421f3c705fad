//! A synthetic traction-sweep campaign directory, for tests and demonstrations until the
//! physics writes real ones. The pitch histories come from an analytic stand-in whose
//! dependence on the inputs is known and smooth:
//!
//! theta(tau) = A [ s((tau - tau0) / w) + c exp(-((tau - tau0 - 2 w) / w)^2) ]
//!
//! with s the logistic function, A = 30 deg tanh(1.5 ln K) (nose down below K = 1, nose up
//! above: the seed's "K > 1" bit) times a per-run jitter (1 + j u), u uniform in [-1, 1]
//! (the unpredictable part, standing in for the random wind), the onset
//! tau0 = 0.45 + (mu - 0.1) - 0.1 tanh(ln K) (more friction: later tip-off), the width
//! w = 0.03 + 0.4 (cg - 0.42) and the overshoot c = 0.3 + 3 (cg - 0.467). Status sequences
//! follow K thresholds (0.3, 1, 2.5) that are not the class edges, so the two recogniser heads
//! are different problems.

use crate::file_metadata as keys;
use std::path::Path;

use rand::{Rng, SeedableRng};

use crate::outcome::RunStatus;
use crate::output::table::{write_parquet, Column, ColumnData};

/// Options of a synthetic campaign.
#[derive(Clone, Debug)]
pub struct SyntheticOptions {
    /// Rows written (ok and not ok).
    pub runs: usize,
    pub seed: u64,
    /// Points per pitch history.
    pub points: usize,
    /// Every `not_ok_every`-th run (run_id % n == n - 1) gets status `no_exit` and no history
    /// (0: none).
    pub not_ok_every: usize,
    /// Relative amplitude jitter j.
    pub amplitude_jitter: f64,
    /// False: the pitch history is computed as for K = 2 whatever K is (a negative control: it
    /// then carries no information on the traction-ratio class; the sequence still follows K).
    pub pitch_depends_on_k: bool,
}

impl Default for SyntheticOptions {
    fn default() -> Self {
        SyntheticOptions {
            runs: 130,
            seed: 2026,
            points: 64,
            not_ok_every: 13, // 10 of 130 not ok: 120 ok runs, the seed's sample size
            amplitude_jitter: 0.05,
            pitch_depends_on_k: true,
        }
    }
}

/// The stand-in's noiseless amplitude in degrees.
pub fn amplitude_deg(k: f64) -> f64 {
    30.0 * (1.5 * k.ln()).tanh()
}

/// The stand-in pitch at normalised time `tau` for amplitude `a_deg`.
pub fn pitch_deg(a_deg: f64, k: f64, friction: f64, cg_factor: f64, tau: f64) -> f64 {
    let tau0 = 0.45 + (friction - 0.1) - 0.1 * k.ln().tanh();
    let w = 0.03 + 0.4 * (cg_factor - 0.42);
    let c = 0.3 + 3.0 * (cg_factor - 0.467);
    let z = (tau - tau0) / w;
    let bump = (-(z - 2.0).powi(2)).exp();
    a_deg * (1.0 / (1.0 + (-z).exp()) + c * bump)
}

/// The stand-in's status sequence.
pub fn status_sequence(k: f64) -> &'static str {
    if k < 0.3 {
        "FLAT_FLOOR>TIP_BREAK>FLAT_RAMP>TIP_SILL>AIRBORNE>CLEAR"
    } else if k < 1.0 {
        "FLAT_FLOOR>TIP_BREAK>FLAT_RAMP>TIP_SILL>CLEAR"
    } else if k < 2.5 {
        "FLAT_FLOOR>TIP_BREAK>AIRBORNE>CLEAR"
    } else {
        "HEEL>AIRBORNE>CLEAR"
    }
}

/// The campaign spec stored in the files' metadata.
pub fn campaign_spec_toml(o: &SyntheticOptions) -> String {
    format!(
        "# Synthetic traction sweep (analytic stand-in for the physics; src/surrogate/synthetic.rs)\n\
         name = \"synthetic-traction-sweep\"\n\
         runs = {}\n\
         seed = {}\n\n\
         [surrogate]\n\
         pitch_history_points = {}\n\
         traction_ratio_bins = [0.1, 0.5, 1.0, 2.0, 4.0]\n\
         seed = 1\n",
        o.runs, o.seed, o.points
    )
}

/// (run_id, seed, K, friction, CG factor, jitter u, ok).
type Row = (u64, u64, f64, f64, f64, f64, bool);

/// Write the campaign as two part files in `dir` (created if needed).
pub fn write_synthetic_campaign(dir: &Path, o: &SyntheticOptions) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(o.seed);
    let mut rows: Vec<Row> = Vec::new();
    for run_id in 0..o.runs as u64 {
        // K log-uniform over the seed's study range 0.1..4.
        let k = (0.1f64.ln() + rng.random::<f64>() * (40.0f64).ln()).exp();
        let mu = 0.05 + 0.15 * rng.random::<f64>();
        let cg = 0.42 + 0.10 * rng.random::<f64>();
        let u = 2.0 * rng.random::<f64>() - 1.0;
        let run_seed = rng.random::<u64>();
        let ok = o.not_ok_every == 0 || run_id % o.not_ok_every as u64 != o.not_ok_every as u64 - 1;
        rows.push((run_id, run_seed, k, mu, cg, u, ok));
    }
    let spec = campaign_spec_toml(o);
    let md = vec![(keys::CAMPAIGN_SPEC.to_string(), spec)];
    // Interleave the runs over two parts, as parallel workers would.
    for part in 0..2u64 {
        let mine: Vec<_> = rows.iter().filter(|r| r.0 % 2 == part).collect();
        let mut cols_pitch = Vec::new();
        let mut status = Vec::new();
        let mut error = Vec::new();
        let mut seq = Vec::new();
        let mut depart = Vec::new();
        let mut max_pitch = Vec::new();
        for &&(_, _, k, mu, cg, u, ok) in &mine {
            if ok {
                // The negative control computes the pitch as for K = 2 whatever K is.
                let k_pitch = if o.pitch_depends_on_k { k } else { 2.0 };
                let a = amplitude_deg(k_pitch) * (1.0 + o.amplitude_jitter * u);
                let p: Vec<f64> = (0..o.points)
                    .map(|i| pitch_deg(a, k_pitch, mu, cg, i as f64 / (o.points - 1) as f64))
                    .collect();
                max_pitch.push(Some(p.iter().fold(0.0_f64, |m, v| m.max(v.abs()))));
                cols_pitch.push(p);
                status.push(Some(RunStatus::Ok.as_str().to_string()));
                error.push(None);
                seq.push(Some(status_sequence(k).to_string()));
                depart.push(Some(2.0 + 1.0 / k));
            } else {
                cols_pitch.push(Vec::new());
                status.push(Some(RunStatus::NoExit.as_str().to_string()));
                error.push(Some("payload still aboard at the time limit".to_string()));
                seq.push(Some("FLAT_FLOOR".to_string()));
                depart.push(None);
                max_pitch.push(None);
            }
        }
        let f = |sel: fn(&Row) -> f64| ColumnData::F64(mine.iter().map(|r| Some(sel(r))).collect());
        let columns = vec![
            Column::new(
                "run_id",
                "-",
                ColumnData::U64(mine.iter().map(|r| r.0).collect()),
            ),
            Column::new(
                "seed",
                "-",
                ColumnData::U64(mine.iter().map(|r| r.1).collect()),
            ),
            Column::new("status", "-", ColumnData::Str(status)),
            Column::new("error", "-", ColumnData::Str(error)),
            Column::new("extraction_traction_ratio", "", f(|r| r.2)),
            Column::new("bay_friction", "", f(|r| r.3)),
            Column::new("payload_cg_factor", "", f(|r| r.4)),
            Column::new("status_sequence", "-", ColumnData::Str(seq)),
            Column::new("departure_time_s", "s", ColumnData::F64(depart)),
            Column::new("max_pitch_deg", "deg", ColumnData::F64(max_pitch)),
            Column::new("pitch_history_deg", "deg", ColumnData::ListF64(cols_pitch)),
        ];
        write_parquet(&dir.join(format!("part-{part:05}.parquet")), &columns, &md)?;
    }
    Ok(())
}
