//! Phase 2: lines-first straightening of the parachute line as a spring network (docs/model.md,
//! phase 2). See `docs/model.md`, section "Phase 2", for the equations as implemented.
//!
//! - [`params`]: [`LineModel::build`] (validation, derived quantities, stability limit);
//! - [`aero`]: Webster coefficients, bundle diameter, Jorgensen's slender body;
//! - [`chain`]: structure-of-arrays state, forces and the RK4 step;
//! - [`deploy`]: initial states, release from the bag, line stretch, bow ratio;
//! - [`laid_out`]: a free deployment that starts with the line out of the bag and straight;
//! - [`probe`]: the derivative with and without its aerodynamics, timed by `airdrop bench`;
//! - this file: the per-thread [`LineWorkspace`] (begin / step / finish) and [`simulate`].

pub mod aero;
pub mod chain;
pub mod deploy;
pub mod laid_out;
pub mod params;
pub mod probe;

pub use params::{LineModel, StabilityLimit};

use crate::model::atmosphere;
use crate::model::handover::HandOver;
use crate::model::wind::WindField;
use crate::model::{steps, EnvModel};
use crate::outcome::{RunStatus, Trace};
use crate::summary::Summary;

use crate::solver::Rk4;
use chain::{ChainParams, Scratch};

/// Vertical travel of the payload after which the air (density, viscosity) is re-evaluated:
/// 0.5 m moves the density by 5e-5 relative in the troposphere.
pub const AIR_REFRESH_M: f64 = 0.5;

/// Buffers and bookkeeping reused across runs by one thread: sized in [`LineWorkspace::begin`],
/// never in [`LineWorkspace::step`].
#[derive(Clone, Debug, Default)]
pub struct LineWorkspace {
    p: ChainParams,
    s: Scratch,
    rk: Rk4,
    /// The chain's state, 4 n_nodes long (layout in [`chain`]).
    y: Vec<f64>,
    /// Deployed lumped masses of nodes 0..=N.
    node_mass: Vec<f64>,
    /// stowed_mass[k] = mass of nodes k+1..=N (what is still in the bag once k is out).
    stowed_mass: Vec<f64>,
    /// Bag's own mass plus half the bridle.
    bag_body_mass: f64,
    pilot_node_mass: f64,
    /// Height at which the air factors were last evaluated.
    air_height_m: f64,
    t_s: f64,
    dt_s: f64,
    steps: u64,
    /// Past this many steps the run ends `diverged` (see [`crate::model::steps`]).
    step_budget: u64,
    time_limit_s: f64,
    after_stretch_s: f64,
    threshold: f64,
    full_length_m: f64,
    bundle_breaking_force_n: f64,
    payload_weight_n: f64,
    t_stretch_s: Option<f64>,
    peak_tension_n: f64,
    peak_payload_overload_g: f64,
    last_attachment_tension_n: f64,
    line_sail_index: f64,
    node_passed_bag: bool,
    status: Option<RunStatus>,
    error: Option<String>,
}

/// Whether the run goes on after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    Running,
    /// Line stretch plus `after_stretch_s`, or the time limit, is reached.
    Finished,
    /// A non-finite state.
    Diverged,
}

/// One traced node at one traced instant of phase 2 (ground frame: x forward, y up).
#[derive(Clone, Debug, PartialEq)]
pub struct LineTraceRow {
    pub t_s: f64,
    /// 0 = payload, then line and canopy nodes, then bag, then pilot.
    pub node: u32,
    pub x_m: f64,
    pub y_m: f64,
    /// Tension of the segment from this node towards the pilot (0 for the pilot). For the last
    /// deployed node before line stretch: the pull-out resistance acting towards the bag.
    pub tension_n: f64,
    pub overload_x_g: f64,
    pub overload_y_g: f64,
}

/// What phase 2 returns.
#[derive(Clone, Debug, PartialEq)]
pub struct LineOutcome {
    pub status: RunStatus,
    pub error: Option<String>,
    /// From the start of phase 2; `None` when the line did not stretch within the time limit.
    pub line_stretch_time_s: Option<f64>,
    pub peak_line_tension_n: f64,
    pub tension_margin: f64,
    pub peak_line_overload_g: f64,
    pub peak_payload_overload_g: f64,
    pub line_sail_index: f64,
    pub line_sail: bool,
    /// The RK4 step used and the number of steps taken.
    pub dt_s: f64,
    pub steps: u64,
    /// Phase-2 time at the end.
    pub end_time_s: f64,
}

impl LineOutcome {
    fn failed(status: RunStatus, error: String) -> Self {
        LineOutcome {
            status,
            error: Some(error),
            line_stretch_time_s: None,
            peak_line_tension_n: f64::NAN,
            tension_margin: f64::NAN,
            peak_line_overload_g: f64::NAN,
            peak_payload_overload_g: f64::NAN,
            line_sail_index: f64::NAN,
            line_sail: false,
            dt_s: f64::NAN,
            steps: 0,
            end_time_s: 0.0,
        }
    }

    /// Write the phase-2 fields of the summary (left null unless the run finished ok).
    pub fn fill_summary(&self, s: &mut Summary) {
        if self.status != RunStatus::Ok {
            return;
        }
        s.line_stretch_time_s = self.line_stretch_time_s;
        s.peak_line_tension_n = Some(self.peak_line_tension_n);
        s.tension_margin = Some(self.tension_margin);
        s.peak_line_overload_g = Some(self.peak_line_overload_g);
        s.peak_payload_overload_g = Some(self.peak_payload_overload_g);
        s.line_sail_index = Some(self.line_sail_index);
        s.line_sail = Some(self.line_sail);
    }
}

impl LineWorkspace {
    /// Set up a run: size every buffer, place the chain in its initial state, check the step
    /// against the stability limit with the real bridle length. Allocates (only when buffers
    /// grow); nothing after it does.
    pub fn begin(
        &mut self,
        m: &LineModel,
        env: &EnvModel,
        wind: &WindField,
        start: Option<&HandOver>,
    ) -> Result<(), String> {
        let init = deploy::initial_state(m, env, wind, start)?;
        let mut dt = m.dt_s;
        if let params::Start::AfterExtraction { .. } = m.start {
            // The bridle's rest length is known only now: re-check the limit with it.
            let lim = m.stability_limit(init.bridle_l0_m);
            if dt > lim.dt_max_s {
                dt = m.admissible_dt(dt, &lim).map_err(|e| e.to_string())?;
            }
        }
        let n_seg = m.segments();
        let n = n_seg + 3;
        self.p.resize(m, &mut self.s);
        self.rk.resize(4 * n);
        self.y.clear();
        self.y.resize(4 * n, 0.0);
        self.node_mass.clone_from(&m.node_mass_kg);
        self.stowed_mass.clear();
        self.stowed_mass.resize(n_seg + 1, 0.0);
        for k in (0..n_seg).rev() {
            self.stowed_mass[k] = self.stowed_mass[k + 1] + self.node_mass[k + 1];
        }
        self.bag_body_mass = m.bag_mass_kg + 0.5 * m.bridle_mass_kg;
        self.pilot_node_mass = m.pilot_mass_kg + 0.5 * m.bridle_mass_kg;
        let bag = n_seg + 1;
        let pilot = n_seg + 2;
        self.p.inv_mass[0] = 1.0 / self.node_mass[0];
        self.p.inv_mass[bag] = 1.0 / (self.bag_body_mass + self.stowed_mass[0]);
        self.p.inv_mass[pilot] = 1.0 / self.pilot_node_mass;
        self.p.bridle_l0 = init.bridle_l0_m;
        self.p.bridle_b = m.bridle_b(init.bridle_l0_m);
        self.p.pilot_drag_area = init.pilot_drag_area_m2;
        self.p.wind_t0 = init.wind_t0_s;
        self.p.windy = !wind.is_calm();
        if self.p.windy {
            self.p.wind.clone_from(wind);
        }
        let y = &mut self.y;
        let mut put = |i: usize, (r, v): ([f64; 2], [f64; 2])| {
            y[i] = r[0];
            y[n + i] = r[1];
            y[2 * n + i] = v[0];
            y[3 * n + i] = v[1];
        };
        put(0, init.payload);
        for i in 1..=bag {
            put(i, init.bag); // stowed nodes ride in the bag
        }
        put(pilot, init.pilot);
        if let Some(angle) = m.laid_out_angle_rad {
            self.lay_out(m, angle);
        }
        // Pinned nodes stay where they start, at rest in the ground frame.
        let y = &mut self.y;
        for &i in &m.pinned_nodes {
            y[2 * n + i] = 0.0;
            y[3 * n + i] = 0.0;
            self.p.pins.push(i);
        }
        self.air_height_m = init.payload.0[1];
        self.p.set_air(&atmosphere::air(self.air_height_m));

        self.t_s = 0.0;
        self.dt_s = dt;
        self.steps = 0;
        // The build bounded the count with its step; a step reduced here is bounded again.
        let n_steps = steps::check_step_count(
            "solver.line_dt_s",
            m.requested_dt_s,
            m.time_limit_s,
            dt,
            "phase 2 (solver.line_time_limit_s, with the step reduced for the bridle at hand-over)",
        )
        .map_err(|e| e.to_string())?;
        self.step_budget = steps::budget(n_steps);
        self.time_limit_s = m.time_limit_s;
        self.after_stretch_s = m.after_stretch_s;
        self.threshold = m.line_sail_threshold;
        self.full_length_m = m.full_length_m;
        self.bundle_breaking_force_n = m.bundle_breaking_force_n;
        self.payload_weight_n = m.payload_mass_kg * m.gravity_mps2;
        // A laid-out start is stretched from the outset.
        self.t_stretch_s = self.p.stretched.then_some(0.0);
        self.peak_tension_n = 0.0;
        self.peak_payload_overload_g = 0.0;
        self.last_attachment_tension_n = 0.0;
        self.line_sail_index = 0.0;
        self.node_passed_bag = false;
        self.status = None;
        self.error = None;
        Ok(())
    }

    /// One RK4 step of `dt_s`, then the release check, the bow ratio and the end conditions.
    /// Peaks and trace rows are sampled at the state at the start of the step (k1). Never
    /// allocates, except for pushing trace rows.
    pub fn step(&mut self, mut trace: Option<&mut Trace<LineTraceRow>>) -> Progress {
        let n = self.p.n_nodes;
        let bag = self.p.bag();
        let t0 = self.t_s;
        let h = self.dt_s;
        let n_dep_start = self.p.n_dep;
        let d_start = {
            let y = &self.y;
            let j = n_dep_start;
            ((y[bag] - y[j]).powi(2) + (y[n + bag] - y[n + j]).powi(2)).sqrt()
        };
        // Air at the payload's height, held for the step and re-evaluated once the payload has
        // moved AIR_REFRESH_M vertically (the density changes by ~1e-4 per metre).
        let h_payload = self.y[n];
        if (h_payload - self.air_height_m).abs() > AIR_REFRESH_M {
            self.air_height_m = h_payload;
            self.p.set_air(&atmosphere::air(h_payload));
        }
        let traced = trace
            .as_ref()
            .is_some_and(|t| self.steps.is_multiple_of(t.every_steps as u64));
        let LineWorkspace {
            p,
            s,
            rk,
            y,
            peak_tension_n,
            peak_payload_overload_g,
            last_attachment_tension_n,
            ..
        } = self;
        let finite = chain::step(rk, y, p, s, t0, h, |s, y, k1| {
            sample(
                p,
                s,
                peak_tension_n,
                peak_payload_overload_g,
                last_attachment_tension_n,
            );
            if traced {
                if let Some(tr) = trace.as_deref_mut() {
                    trace_rows(p, s, y, k1, t0, &mut tr.rows);
                }
            }
        });
        self.steps += 1;
        self.t_s = t0 + h;
        if !finite {
            self.status = Some(RunStatus::Diverged);
            self.error = Some(format!(
                "non-finite line state at t = {:.6} s (phase 2, step {})",
                self.t_s, self.steps
            ));
            return Progress::Diverged;
        }
        let was_stretched = self.p.stretched;
        if !was_stretched {
            self.release(t0, h, n_dep_start, d_start);
            if !self.p.stretched {
                self.measure_bow();
            }
        }
        if self.steps > self.step_budget {
            self.status = Some(RunStatus::Diverged);
            self.error = Some(format!(
                "phase 2 took more than {} steps (its bound from the time limit and step) \
                 without ending, at t = {} s",
                self.step_budget, self.t_s
            ));
            return Progress::Diverged;
        }
        let done = match self.t_stretch_s {
            Some(ts) => self.t_s >= ts + self.after_stretch_s,
            None => false,
        } || self.t_s >= self.time_limit_s;
        if done {
            Progress::Finished
        } else {
            Progress::Running
        }
    }

    /// Close the run: sample the final state (peaks, last trace rows) and set the status.
    pub fn finish(&mut self, trace: Option<&mut Trace<LineTraceRow>>) {
        if self.status.is_some() {
            return;
        }
        let LineWorkspace {
            p,
            s,
            rk,
            y,
            peak_tension_n,
            peak_payload_overload_g,
            last_attachment_tension_n,
            t_s,
            ..
        } = self;
        rk.first_stage(&mut chain::ChainRhs { p, s }, *t_s, y);
        sample(
            p,
            s,
            peak_tension_n,
            peak_payload_overload_g,
            last_attachment_tension_n,
        );
        if let Some(tr) = trace {
            trace_rows(p, s, y, rk.k1(), *t_s, &mut tr.rows);
        }
        if self.t_stretch_s.is_none() {
            // Its tension so far is no snatch load: a status of its own keeps it out of the
            // statistics of results.
            self.status = Some(RunStatus::NoStretch);
            self.error = Some(format!(
                "the line did not stretch within solver.line_time_limit_s = {} s ({} of {} \
                 line and canopy nodes out of the bag)",
                self.time_limit_s, self.p.n_dep, self.p.n_seg
            ));
            return;
        }
        self.status = Some(RunStatus::Ok);
    }

    /// The run's result (status `Failed` if called before [`LineWorkspace::finish`]).
    pub fn outcome(&self) -> LineOutcome {
        let status = match self.status {
            Some(s) => s,
            None => return LineOutcome::failed(RunStatus::Failed, "phase 2 not finished".into()),
        };
        let peak = self.peak_tension_n;
        LineOutcome {
            status,
            error: self.error.clone(),
            line_stretch_time_s: self.t_stretch_s,
            peak_line_tension_n: peak,
            tension_margin: self.bundle_breaking_force_n / peak - 1.0,
            peak_line_overload_g: peak / self.payload_weight_n,
            peak_payload_overload_g: self.peak_payload_overload_g,
            line_sail_index: self.line_sail_index,
            line_sail: self.line_sail_index > self.threshold || self.node_passed_bag,
            dt_s: self.dt_s,
            steps: self.steps,
            end_time_s: self.t_s,
        }
    }

    // ---- Inspection and test hooks (no allocation) ----

    /// Phase-2 time.
    pub fn t_s(&self) -> f64 {
        self.t_s
    }
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }
    pub fn node_count(&self) -> usize {
        self.p.n_nodes
    }
    /// The compiled copy of the line's stepping code this workspace runs (at first the fastest
    /// the CPU has: [`chain::Kernel::detect`]).
    pub fn kernel(&self) -> chain::Kernel {
        self.p.kernel()
    }
    /// Run kernel `k` from now on, in every later run of this workspace, if the CPU runs it
    /// (else nothing changes and false is returned). The kernels give the same bits: the
    /// choice is there so that tests and `airdrop bench` can compare them.
    pub fn set_kernel(&mut self, k: chain::Kernel) -> bool {
        self.p.set_kernel(k)
    }
    /// Number of line/canopy nodes out of the bag.
    pub fn n_deployed(&self) -> usize {
        self.p.n_dep
    }
    pub fn is_stretched(&self) -> bool {
        self.p.stretched
    }
    pub fn line_stretch_time_s(&self) -> Option<f64> {
        self.t_stretch_s
    }
    pub fn bridle_rest_length_m(&self) -> f64 {
        self.p.bridle_l0
    }
    /// Attachment tension at the start of the last step (segment 1, or the pull-out
    /// resistance before the first node is out).
    pub fn attachment_tension_n(&self) -> f64 {
        self.last_attachment_tension_n
    }
    pub fn x_m(&self) -> &[f64] {
        &self.y[..self.p.n_nodes]
    }
    pub fn y_m(&self) -> &[f64] {
        let n = self.p.n_nodes;
        &self.y[n..2 * n]
    }
    pub fn vx_mps(&self) -> &[f64] {
        let n = self.p.n_nodes;
        &self.y[2 * n..3 * n]
    }
    pub fn vy_mps(&self) -> &[f64] {
        let n = self.p.n_nodes;
        &self.y[3 * n..4 * n]
    }
    /// Mass moving with node `i` as its own: stowed nodes 0; after stretch the apex carries
    /// the bag and the bag reports 0, so that sum of mass_kg(i) v_i is the momentum.
    pub fn mass_kg(&self, i: usize) -> f64 {
        let big_n = self.p.n_seg;
        let bag = big_n + 1;
        if i == bag {
            if self.p.stretched {
                0.0
            } else {
                self.bag_body_mass + self.stowed_mass[self.p.n_dep]
            }
        } else if i == bag + 1 {
            self.pilot_node_mass
        } else if i > self.p.n_dep {
            0.0
        } else if i == big_n && self.p.stretched {
            self.node_mass[i] + self.bag_body_mass
        } else {
            self.node_mass[i]
        }
    }
    /// Hold node `i` fixed (anchored test configurations).
    pub fn pin(&mut self, i: usize) {
        self.p.pins.push(i);
    }
    /// Put the chain in a fully deployed, stretched configuration (bag on the apex) with the
    /// given node states (length `node_count()`; the bag's entry is replaced by the apex's).
    /// The run's stretch time is set to now.
    pub fn set_full_chain(&mut self, pos: &[[f64; 2]], vel: &[[f64; 2]]) {
        let n = self.p.n_nodes;
        let big_n = self.p.n_seg;
        assert!(pos.len() == n && vel.len() == n);
        for i in 0..n {
            let src = if i == big_n + 1 { big_n } else { i };
            self.y[i] = pos[src][0];
            self.y[n + i] = pos[src][1];
            self.y[2 * n + i] = vel[src][0];
            self.y[3 * n + i] = vel[src][1];
        }
        self.p.n_dep = big_n;
        self.p.stretched = true;
        for i in 1..big_n {
            self.p.inv_mass[i] = 1.0 / self.node_mass[i];
        }
        let inv = 1.0 / (self.node_mass[big_n] + self.bag_body_mass);
        self.p.inv_mass[big_n] = inv;
        self.p.inv_mass[big_n + 1] = inv;
        self.t_stretch_s = Some(self.t_s);
    }
    /// Override the step budget set by [`LineWorkspace::begin`] (tests of the in-loop guard,
    /// which validation keeps out of reach).
    pub fn set_step_budget(&mut self, steps: u64) {
        self.step_budget = steps;
    }
    /// Override the bridle's rest length (test configurations).
    pub fn set_bridle_rest_length(&mut self, l0_m: f64, b_ns: f64) {
        self.p.bridle_l0 = l0_m;
        self.p.bridle_b = b_ns;
    }
}

/// Peaks from the derivative evaluated at the start of a step.
fn sample(
    p: &ChainParams,
    s: &Scratch,
    peak_tension: &mut f64,
    peak_overload: &mut f64,
    last_tension: &mut f64,
) {
    let t = if p.n_dep >= 1 {
        s.tension[1]
    } else {
        s.pullout_force
    };
    *last_tension = t;
    *peak_tension = peak_tension.max(t);
    // Specific force (a - g_vec) / g of the payload node = (line + aero force) / (m g).
    let f = s.payload_force;
    let ov = (f[0] * f[0] + f[1] * f[1]).sqrt() * p.inv_mass[0] / p.gravity;
    *peak_overload = peak_overload.max(ov);
}

fn trace_rows(
    p: &ChainParams,
    s: &Scratch,
    y: &[f64],
    k1: &[f64],
    t: f64,
    rows: &mut Vec<LineTraceRow>,
) {
    let n = p.n_nodes;
    let g = p.gravity;
    let mut row = |i: usize, tension: f64| {
        rows.push(LineTraceRow {
            t_s: t,
            node: i as u32,
            x_m: y[i],
            y_m: y[n + i],
            tension_n: tension,
            overload_x_g: k1[2 * n + i] / g,
            overload_y_g: (k1[3 * n + i] + g) / g,
        });
    };
    for i in 0..=p.n_dep {
        let tension = if i < p.n_dep {
            s.tension[i + 1]
        } else if p.stretched {
            s.bridle_tension
        } else {
            s.pullout_force
        };
        row(i, tension);
    }
    row(p.bag(), s.bridle_tension);
    row(p.pilot(), 0.0);
}

/// Run phase 2 from `start` (phase 1's hand-over, or `None` for a free deployment).
pub fn simulate(
    model: &LineModel,
    env: &EnvModel,
    wind: &WindField,
    start: Option<&HandOver>,
    ws: &mut LineWorkspace,
    mut trace: Option<&mut Trace<LineTraceRow>>,
) -> LineOutcome {
    if let Err(e) = ws.begin(model, env, wind, start) {
        return LineOutcome::failed(RunStatus::Failed, e);
    }
    loop {
        match ws.step(trace.as_deref_mut()) {
            Progress::Running => {}
            Progress::Finished => break,
            Progress::Diverged => return ws.outcome(),
        }
    }
    ws.finish(trace);
    ws.outcome()
}
