//! Bounds on the work of one run: the step count of each phase, checked when the model is
//! built, and the step budget the loops enforce while they run.
//!
//! A run is a fixed-step integration over a bounded time, so its step count is the time span
//! over the step. Validation refuses a span / step above [`MAX_STEPS`] (a step of 1e-300 s
//! would never end, one of 1e-9 s would take hours); the loops then carry a budget computed
//! from the step they actually use, so that no input, whatever slips past validation (a step
//! reduced at run time, round-off of the accumulated time), can keep a worker busy forever:
//! a run over its budget ends `diverged` with the reason. The guard counts steps, never the
//! wall clock, so it is deterministic.

use crate::error::{show, InputError};

/// The most steps one phase of one run may take: 100 times the shipped heavy-cargo phase 2
/// (10 s at 1e-4 s), about half a minute of one core for the shipped line sizes.
pub const MAX_STEPS: u64 = 10_000_000;

/// ceil(span / dt) as a step count, saturating (span and dt are finite and positive).
pub fn step_count(span_s: f64, dt_s: f64) -> u64 {
    let n = (span_s / dt_s).ceil();
    if n >= u64::MAX as f64 {
        u64::MAX
    } else {
        n as u64
    }
}

/// Refuse a phase whose `span_s` (its longest possible duration) takes more than
/// [`MAX_STEPS`] steps of `dt_s`. `path` and `value` name the field held responsible, `what`
/// explains the span.
pub fn check_step_count(
    path: &str,
    value: f64,
    span_s: f64,
    dt_s: f64,
    what: &str,
) -> Result<u64, InputError> {
    let n = step_count(span_s, dt_s);
    if n > MAX_STEPS {
        return Err(InputError::new(
            path,
            show(value),
            format!(
                "{what} lasts up to {span_s:e} s, which at a step of {dt_s:e} s is {} steps; a \
                 phase may take at most {MAX_STEPS} steps (a step >= {:e} s)",
                show((span_s / dt_s).ceil()),
                span_s / MAX_STEPS as f64
            ),
        ));
    }
    Ok(n)
}

/// The loop's budget for a phase of at most `steps` steps: a little slack for the round-off of
/// a time accumulated step by step (at most `steps` eps relative, 2.2e-9 at [`MAX_STEPS`],
/// far below the 2^-20 allowed) and for a partial last step.
pub fn budget(steps: u64) -> u64 {
    steps.saturating_add(steps >> 20).saturating_add(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_saturate_and_refusals_name_the_bound() {
        assert_eq!(step_count(30.0, 0.05), 600);
        assert_eq!(step_count(30.0, 1e-300), u64::MAX);
        assert_eq!(step_count(1e300, 1e-300), u64::MAX);
        assert!(check_step_count("solver.dt_s", 0.05, 30.2, 0.05, "phase 1").is_ok());
        let e = check_step_count("solver.dt_s", 1e-9, 30.2, 1e-9, "phase 1").unwrap_err();
        assert_eq!(e.path, "solver.dt_s");
        assert!(e.rule.contains("10000000"), "{}", e.rule);
        assert_eq!(budget(u64::MAX), u64::MAX);
        assert_eq!(budget(600), 602);
    }
}
