//! Phase 1 as a stepper: [`ExtractionStepper::begin`] (the status at the start),
//! [`ExtractionStepper::step`] (one grid step of RK4, with the events inside it located and
//! handled), [`ExtractionStepper::finish`] (the hand-over or the reason the payload stayed
//! aboard). [`super::simulate`] runs the three.

use super::dynamics::{split, Dyn, Rhs, State};
use super::events::{self, clear_slot, EventEval, GAP_TOUCH_M, MAX_EVENTS_PER_STEP};
use super::kane::ActiveSet;
use super::recording::{trace_row, ExtractionOutcome, ExtractionTraceRow, Recorder};
use super::transitions::{self, PLASTIC_AFTER_EVENTS};
use super::{ExtractionModel, ExtractionWorkspace, MAX_PITCH_DEG};
use crate::model::handover::HandOver;
use crate::model::steps;
use crate::model::wind::WindField;
use crate::outcome::Phase1Status;
use crate::outcome::{RunStatus, Trace};

/// What a step leaves the phase in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Call [`ExtractionStepper::step`] again.
    Running,
    /// The phase is over (the time after CLEAR has run out, the time limit is reached, or the
    /// payload slid to the forward end of the floor): call [`ExtractionStepper::finish`].
    Finished,
    /// The run failed (its reason is in the outcome): call [`ExtractionStepper::finish`].
    Diverged,
}

/// One run of phase 1 in progress.
pub struct ExtractionStepper<'a> {
    m: &'a ExtractionModel,
    d: Dyn<'a>,
    ws: &'a mut ExtractionWorkspace,
    trace: Option<&'a mut Trace<ExtractionTraceRow>>,
    rec: Recorder<'a>,
    nslots: usize,
    /// Keep every `every`-th grid step in the trace.
    every: u64,
    budget: u64,
    t: f64,
    y: State,
    /// Grid steps taken.
    k: u64,
    set: ActiveSet,
    cleared: bool,
    status: Phase1Status,
    in_contact: bool,
    slid_forward: bool,
    /// The event functions and the first RK4 stage at (t, y) under `set` are known (in
    /// `ws.ev_start` and `ev_start`): a step without an event ends with them evaluated at its
    /// (projected) end state.
    start_known: bool,
    ev_start: EventEval,
    progress: Progress,
}

impl<'a> ExtractionStepper<'a> {
    /// Size the buffers, choose the status at the start (projecting the initial state onto
    /// its constraints) and record it.
    pub fn begin(
        model: &'a ExtractionModel,
        wind: &'a WindField,
        ws: &'a mut ExtractionWorkspace,
        trace: Option<&'a mut Trace<ExtractionTraceRow>>,
    ) -> Self {
        let d = Dyn::new(model, wind);
        let nslots = clear_slot(model.candidates.len()) + 1;
        for b in [&mut ws.ev_start, &mut ws.ev_end] {
            b.clear();
            b.resize(nslots, 0.0);
        }
        let q0 = model.initial_q;
        let u0 = model.initial_u;
        let y: State = [q0[0], q0[1], q0[2], u0[0], u0[1], u0[2]];
        let every = trace.as_ref().map_or(1, |t| t.every_steps.max(1)) as u64;
        let mut st = ExtractionStepper {
            m: model,
            d,
            ws,
            trace,
            rec: Recorder::new(model, &y),
            nslots,
            every,
            budget: steps::budget(model.max_steps),
            t: 0.0,
            y,
            k: 0,
            set: ActiveSet::free(),
            cleared: false,
            status: Phase1Status::Airborne, // the status of `ActiveSet::free()` before contact selection
            in_contact: false,
            slid_forward: false,
            start_known: false,
            ev_start: EventEval::default(),
            progress: Progress::Running,
        };
        st.set = match st.d.select(0.0, &mut st.y, false) {
            Ok(s) => s,
            Err(e) => {
                st.rec.fail(0.0, &st.y, e);
                st.progress = Progress::Diverged;
                return st;
            }
        };
        let y = st.y;
        st.cleared = st.set.len == 0 && st.d.corners_aft_of_sill(&split(&y).0) < 0.0;
        st.status = st.name_of_status();
        st.rec.push_status(st.status, 0.0);
        if st.cleared {
            st.rec.out.clear_time_s = Some(0.0);
            st.rec.out.exit_velocity_mps = Some(y[3].hypot(y[4]));
        }
        st.in_contact = st.set.len > 0;
        if !st.in_contact && !model.candidates.is_empty() {
            st.rec.out.departure_time_s = Some(0.0);
            st.rec.out.pitch_at_departure_deg = Some(y[2].to_degrees());
        }
        st.rec.sample(0.0, &y);
        st.trace_now(false);
        st
    }

    /// The status of the active set.
    fn name_of_status(&self) -> Phase1Status {
        let m = self.m;
        transitions::status_name(
            &self.set,
            m.floor.points.len() - 1,
            |s| m.floor.is_horizontal(s),
            self.cleared,
        )
    }

    /// A trace row at the current state, if a trace is kept.
    fn trace_now(&mut self, event: bool) {
        trace_row(
            self.m,
            &self.d,
            &self.set,
            self.t,
            &self.y,
            self.status,
            event,
            &mut self.trace,
        );
    }

    /// The run fails at (t, y).
    fn fail(&mut self, t: f64, y: &State, why: String) -> Progress {
        self.rec.fail(t, y, why);
        self.progress = Progress::Diverged;
        self.progress
    }

    /// The end of the phase: after_clear_s past CLEAR, or the time limit.
    fn t_end(&self) -> f64 {
        match self.rec.out.clear_time_s {
            Some(tc) => tc + self.m.after_clear_s,
            None => self.m.time_limit_s,
        }
    }

    /// One grid step: RK4 to the next grid time (or the end of the phase), each event inside
    /// it located and handled, then the per-step checks (step budget, pitch, forward end).
    /// A CLEAR event moves the end of the phase: the step then returns at the event, and the
    /// next call finishes the grid step from there.
    pub fn step(&mut self) -> Progress {
        if self.progress != Progress::Running {
            return self.progress;
        }
        let t_end = self.t_end();
        if self.t >= t_end {
            self.progress = Progress::Finished;
            return self.progress;
        }
        let t_to = ((self.k + 1) as f64 * self.m.dt_s).min(t_end);
        let mut n_events = 0;
        let mut projected = false;
        while self.t < t_to {
            match self.sub_step(t_to, &mut n_events) {
                Ok(Some(SubStep::ReachedGrid)) => {
                    projected = true;
                    break;
                }
                Ok(Some(SubStep::MovedEnd)) => break,
                Ok(None) => {}
                Err(()) => return self.progress,
            }
        }
        if self.t < t_to {
            // Left early (CLEAR moved the end): finish this grid step from the event.
            return Progress::Running;
        }
        self.end_of_grid_step(projected)
    }

    /// From (t, y) towards `t_to`: RK4, then the earliest event in the step, if any, handled.
    /// Ok(Some(ReachedGrid)): no event, the state is at `t_to`; Ok(Some(MovedEnd)): an event
    /// made the payload CLEAR, which moves the end of the phase; Ok(None): an event was handled,
    /// the step goes on from it; Err: the run failed.
    fn sub_step(&mut self, t_to: f64, n_events: &mut usize) -> Result<Option<SubStep>, ()> {
        let (t, y) = (self.t, self.y);
        let h = t_to - t;
        let d = &self.d;
        let ws = &mut *self.ws;
        let set = self.set;
        let cleared = self.cleared;
        if !self.start_known {
            self.ev_start = d.events(&set, cleared, t, &y, &mut ws.ev_start);
        }
        // The first stage, shared by the step and by every sub-step that locates an event in
        // it.
        match &self.ev_start.derivative {
            Some(k1) => ws.rk.set_first_stage(k1),
            None => ws.rk.first_stage(&mut Rhs { d, set: &set }, t, &y),
        }
        let mut y1 = y;
        if !ws.rk.advance(&mut Rhs { d, set: &set }, t, &mut y1, h) {
            self.fail(
                t,
                &y,
                format!("non-finite state in the step from t = {t} s"),
            );
            return Err(());
        }
        // Remove the step's drift off the constraints before judging its end, so that the
        // end's event functions are the next step's start ones.
        d.project(&set, &mut y1, false);
        let ev_end = d.events(&set, cleared, t_to, &y1, &mut ws.ev_end);
        let mut best: Option<(f64, usize)> = None;
        for slot in 0..self.nslots {
            let (f0, f1) = (ws.ev_start[slot], ws.ev_end[slot]);
            // A function already negative at the start (round-off, or drift of a constraint
            // inside a long step) triggers only if it gets worse.
            if f1 < 0.0 && (f0 >= 0.0 || f1 < f0 - GAP_TOUCH_M) {
                let hs = events::locate(d, &mut ws.rk, &set, cleared, t, &y, h, slot, f0, f1);
                if best.is_none_or(|(b, _)| hs < b) {
                    best = Some((hs, slot));
                }
            }
        }
        if let Some((hs, slot)) = d.missed_touch(
            &mut ws.rk,
            &set,
            cleared,
            t,
            &y,
            &y1,
            h,
            &self.ev_start,
            &ev_end,
            &ws.ev_start,
        ) {
            if best.is_none_or(|(b, _)| hs < b) {
                best = Some((hs, slot));
            }
        }
        let Some((hs, slot)) = best else {
            self.rec.sample_between(t, &y, t_to, &y1);
            self.y = y1;
            self.t = t_to;
            std::mem::swap(&mut ws.ev_start, &mut ws.ev_end);
            self.ev_start = ev_end;
            self.start_known = true;
            return Ok(Some(SubStep::ReachedGrid));
        };
        self.start_known = false;
        *n_events += 1;
        self.rec.out.events += 1;
        self.rec.out.max_events_per_step = self.rec.out.max_events_per_step.max(*n_events);
        if *n_events > MAX_EVENTS_PER_STEP {
            self.fail(
                t,
                &y,
                format!(
                    "more than {MAX_EVENTS_PER_STEP} events in the step ending at t = {t_to} s (Zeno)"
                ),
            );
            return Err(());
        }
        let ye = if hs >= h {
            y1
        } else {
            d.sub_step(&mut ws.rk, &set, t, &y, hs)
        };
        let te = if hs >= h { t_to } else { t + hs };
        if !ye.iter().all(|v| v.is_finite()) {
            self.fail(te, &ye, format!("non-finite state at t = {te} s"));
            return Err(());
        }
        self.rec.sample_between(t, &y, te, &ye);
        self.rec.sample(te, &ye);
        self.transition(te, ye, slot, *n_events)?;
        if self.cleared && self.rec.out.clear_time_s == Some(te) {
            // The end of the phase moved: recompute the step's end.
            return Ok(Some(SubStep::MovedEnd));
        }
        Ok(None)
    }

    /// The event of `slot` at (te, ye): the new status (CLEAR, or the active set chosen after
    /// the impact), its records, and the state moved to the event.
    fn transition(
        &mut self,
        te: f64,
        mut ye: State,
        slot: usize,
        n_events: usize,
    ) -> Result<(), ()> {
        let d = &self.d;
        if slot == clear_slot(self.m.candidates.len()) {
            self.cleared = true;
        } else {
            // The drift of the old constraints inside the step belongs to the old status:
            // remove it before deciding the new one.
            d.project(&self.set, &mut ye, false);
            self.set = match d.select(te, &mut ye, n_events >= PLASTIC_AFTER_EVENTS) {
                Ok(s) => s,
                Err(e) => {
                    self.fail(te, &ye, e);
                    return Err(());
                }
            };
            // Within RANGE_TOL_M: the S-leaves-the-face transfer puts the trailing corner at
            // the sill up to round-off.
            self.cleared =
                self.set.len == 0 && d.corners_aft_of_sill(&split(&ye).0) < events::RANGE_TOL_M;
        }
        let out = &mut self.rec.out;
        if self.cleared && out.clear_time_s.is_none() {
            out.clear_time_s = Some(te);
            out.exit_velocity_mps = Some(ye[3].hypot(ye[4]));
        }
        if self.in_contact && self.set.len == 0 {
            out.departure_time_s = Some(te);
            out.pitch_at_departure_deg = Some(ye[2].to_degrees());
        } else if self.set.len > 0 {
            out.departure_time_s = None;
            out.pitch_at_departure_deg = None;
        }
        self.in_contact = self.set.len > 0;
        self.status = self.name_of_status();
        self.rec.push_status(self.status, te);
        self.y = ye;
        self.t = te;
        self.rec.sample(te, &ye);
        self.trace_now(true);
        Ok(())
    }

    /// The checks at the end of a grid step (the state at the grid time).
    fn end_of_grid_step(&mut self, projected: bool) -> Progress {
        let m = self.m;
        if !projected {
            // The step ended at an event: its state was projected by the new status already;
            // this removes nothing but round-off, and the event functions are re-evaluated.
            self.d.project(&self.set, &mut self.y, false);
            self.start_known = false;
        }
        self.k += 1;
        self.rec.out.steps = self.k;
        let (t, y) = (self.t, self.y);
        self.rec.sample(t, &y);
        if self.k > self.budget {
            let budget = self.budget;
            return self.fail(
                t,
                &y,
                format!(
                    "phase 1 took more than {budget} steps (its bound from the time limit, \
                     after-clear time and step) without ending, at t = {t} s"
                ),
            );
        }
        if self.rec.out.max_pitch_deg > MAX_PITCH_DEG {
            let pitch = self.rec.out.max_pitch_deg;
            return self.fail(
                t,
                &y,
                format!(
                    "the payload pitched {pitch:.1} deg by t = {t:.3} s, beyond a half turn: \
                     it has left phase 1's model (a rigid box on the floor pulled along its \
                     line), and its results would be nonsense"
                ),
            );
        }
        if self.k.is_multiple_of(self.every) {
            self.trace_now(false);
        }
        // The floor ends forward at its first point (the forward bulkhead): a payload whose
        // pull does not beat gravity along a nose-down floor slides there and stays aboard.
        if !self.cleared && !m.candidates.is_empty() && self.d.forward_of_floor(&split(&y).0) {
            self.slid_forward = true;
            self.progress = Progress::Finished;
        }
        self.progress
    }

    /// The outcome: on a failure, as it stood then; otherwise the hand-over to phase 2 if the
    /// payload cleared the bay, or the reason it is still aboard (`no_exit`).
    pub fn finish(self) -> ExtractionOutcome {
        let ExtractionStepper {
            m,
            mut rec,
            t,
            y,
            status,
            slid_forward,
            progress,
            ..
        } = self;
        if progress == Progress::Diverged {
            return rec.out;
        }
        rec.end(t, &y);
        if rec.out.clear_time_s.is_some() {
            rec.out.handover = Some(HandOver {
                t_s: t,
                cg_bay_m: [y[0], y[1]],
                cg_velocity_bay_mps: [y[3], y[4]],
                chute_bay_m: [m.chute_bay_m.x, m.chute_bay_m.y],
                chute_drag_area_m2: m.chute_drag_area_m2,
            });
            return rec.out;
        }
        rec.out.status = RunStatus::NoExit;
        let q0 = m.initial_q;
        let moved = (y[0] - q0[0]).hypot(y[1] - q0[1]);
        let why = if slid_forward {
            format!(
                "the payload slid forward to the forward end of the floor at t = {t:.3} s: the \
                 pull (traction ratio {}) does not beat gravity along the nose-down floor",
                m.traction_ratio
            )
        } else if moved < 1e-9 && m.traction_ratio <= m.static_friction {
            format!(
                "the payload never moved: static friction holds it (traction ratio {} <= \
                 static friction {})",
                m.traction_ratio, m.static_friction
            )
        } else {
            format!(
                "the payload is still aboard at the time limit {} s (status {status}, moved {moved:.3} m)",
                m.time_limit_s
            )
        };
        rec.out.error = Some(why);
        rec.out
    }
}

/// How a sub-step of a grid step ended, when it ended the loop over the grid step's events.
enum SubStep {
    /// No event: the state is at the grid time.
    ReachedGrid,
    /// An event made the payload CLEAR, which moves the end of the phase.
    MovedEnd,
}
