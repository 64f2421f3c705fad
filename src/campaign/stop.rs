//! Adaptive stopping (`[stop]`): run until every target holds, deterministically.
//!
//! The rule looks only at the prefix of run_ids 0..n: n is the first multiple of `check_every`
//! (or `max_runs`) at which every target holds on the rows 0..n, or `max_runs` if none does.
//! Since a row depends only on (spec, run_id), the stop point never depends on threads, shards,
//! kills or timing. A process works through its run_ids in blocks of `check_every` and, before
//! each block, evaluates the rule on the directory's complete prefix (every shard's parts); runs
//! past the stop point that a shard had already computed stay in its parts, outside the result:
//! `airdrop status` and `airdrop merge` keep the rows 0..n only.
//!
//! Targets: an event's 95 % Wilson interval half-width, absolute or relative to the estimate;
//! a quantile's distribution-free 95 % interval (between two order statistics whose ranks come
//! from the binomial distribution of the number of values below the quantile), half its width,
//! absolute or relative to the estimate.

use serde::Deserialize;
use statrs::distribution::{Binomial, DiscreteCDF};

use crate::campaign::events::Event;
use crate::campaign::stats::{exact_quantile, wilson, CONFIDENCE, Z95};
use crate::error::InputError;
use crate::summary::{FieldKind, SUMMARY_FIELDS};

/// A width target: exactly one of the two.
#[derive(Clone, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Width {
    pub half_width: Option<f64>,
    pub relative_half_width: Option<f64>,
}

/// A target on an event's probability.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EventTarget {
    pub event: String,
    pub column: String,
    pub width: Width,
}

/// A target on a quantile of a summary field.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct QuantileTarget {
    pub field: String,
    pub q: f64,
    pub width: Width,
}

/// The `[stop]` table, validated.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StopRule {
    pub check_every: u64,
    pub max_runs: u64,
    pub events: Vec<EventTarget>,
    pub quantiles: Vec<QuantileTarget>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStop {
    check_every: u64,
    max_runs: u64,
    #[serde(default)]
    events: toml::Table,
    #[serde(default)]
    quantiles: Vec<RawQuantile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawQuantile {
    field: String,
    q: f64,
    half_width: Option<f64>,
    relative_half_width: Option<f64>,
}

fn check_width(path: &str, w: &Width) -> Result<(), InputError> {
    match (w.half_width, w.relative_half_width) {
        (Some(x), None) | (None, Some(x)) if x.is_finite() && x > 0.0 => Ok(()),
        (Some(x), None) | (None, Some(x)) => {
            Err(InputError::new(path, x, "a half-width must be > 0"))
        }
        _ => Err(InputError::new(
            path,
            "",
            "give exactly one of half_width and relative_half_width",
        )),
    }
}

impl StopRule {
    /// Parse `[stop]` (`value`) against the campaign's events. `runs_override` is `--runs`,
    /// which replaces `max_runs`.
    pub fn parse(
        value: &toml::Value,
        events: &[Event],
        runs_override: Option<u64>,
    ) -> Result<StopRule, InputError> {
        let raw: RawStop = value.clone().try_into().map_err(|e: toml::de::Error| {
            InputError::new("stop", "", e.message().trim_end().to_string())
        })?;
        let max_runs = runs_override.unwrap_or(raw.max_runs);
        if max_runs == 0 || max_runs > crate::campaign::unit_cube::MAX_DESIGN_RUNS {
            return Err(InputError::new(
                "stop.max_runs",
                max_runs,
                "must lie in [1, 4294967295]",
            ));
        }
        if raw.check_every == 0 || raw.check_every > max_runs {
            return Err(InputError::new(
                "stop.check_every",
                raw.check_every,
                format!("must lie in [1, max_runs = {max_runs}]"),
            ));
        }
        let mut ev = Vec::new();
        for (name, v) in &raw.events {
            let path = format!("stop.events.{name}");
            let Some(e) = events.iter().find(|e| &e.name == name) else {
                return Err(InputError::new(
                    &path,
                    "",
                    format!(
                        "names no event of [events] (events: {})",
                        events
                            .iter()
                            .map(|e| e.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            };
            let width: Width = v.clone().try_into().map_err(|e: toml::de::Error| {
                InputError::new(&path, v, e.message().trim_end().to_string())
            })?;
            check_width(&path, &width)?;
            ev.push(EventTarget {
                event: name.clone(),
                column: e.column.clone(),
                width,
            });
        }
        let mut qs = Vec::new();
        for (i, q) in raw.quantiles.iter().enumerate() {
            let path = format!("stop.quantiles.{i}");
            let ok = SUMMARY_FIELDS
                .iter()
                .any(|f| f.name == q.field && f.kind == FieldKind::F64);
            if !ok {
                return Err(InputError::new(
                    format!("{path}.field"),
                    &q.field,
                    "is not a numeric summary field",
                ));
            }
            if !(q.q > 0.0 && q.q < 1.0) {
                return Err(InputError::new(
                    format!("{path}.q"),
                    q.q,
                    "must lie in (0, 1)",
                ));
            }
            let width = Width {
                half_width: q.half_width,
                relative_half_width: q.relative_half_width,
            };
            check_width(&path, &width)?;
            qs.push(QuantileTarget {
                field: q.field.clone(),
                q: q.q,
                width,
            });
        }
        if ev.is_empty() && qs.is_empty() {
            return Err(InputError::new(
                "stop",
                "",
                "needs at least one target under stop.events or stop.quantiles",
            ));
        }
        Ok(StopRule {
            check_every: raw.check_every,
            max_runs,
            events: ev,
            quantiles: qs,
        })
    }

    /// The checkpoints: multiples of check_every below max_runs, then max_runs.
    pub fn checkpoints(&self) -> impl Iterator<Item = u64> + '_ {
        let ce = self.check_every;
        (1..=self.max_runs.div_ceil(ce)).map(move |b| (b * ce).min(self.max_runs))
    }

    /// The columns the rule reads.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = self.events.iter().map(|e| e.column.clone()).collect();
        c.extend(self.quantiles.iter().map(|q| q.field.clone()));
        c.sort();
        c.dedup();
        c
    }

    /// The rule's text for summaries.
    pub fn describe(&self) -> String {
        let w = |w: &Width| match (w.half_width, w.relative_half_width) {
            (Some(h), _) => format!("half-width <= {h}"),
            (_, Some(r)) => format!("relative half-width <= {r}"),
            _ => unreachable!("validated"),
        };
        let mut parts: Vec<String> = self
            .events
            .iter()
            .map(|e| format!("P({}) 95% Wilson {}", e.event, w(&e.width)))
            .collect();
        parts.extend(self.quantiles.iter().map(|q| {
            format!(
                "{} q{} 95% order-statistic interval {}",
                q.field,
                q.q,
                w(&q.width)
            )
        }));
        format!(
            "stop at the first multiple of {} runs (at most {}) where {}",
            self.check_every,
            self.max_runs,
            parts.join(" and ")
        )
    }
}

/// The 0-based ranks of the order statistics bounding the q-quantile of n values with coverage
/// at least `conf`. With B ~ Binomial(n, q) the number of values below the quantile and 1-based
/// ranks l < u, x_(l) <= quantile <= x_(u) holds exactly when l <= B <= u - 1; l is the largest
/// rank with P(B <= l - 1) <= alpha/2 and u the smallest with P(B <= u - 1) >= 1 - alpha/2.
/// None when n is too small for either end.
pub fn quantile_interval_ranks(n: u64, q: f64, conf: f64) -> Option<(usize, usize)> {
    if n == 0 {
        return None;
    }
    let alpha = 1.0 - conf;
    let b = Binomial::new(q, n).expect("q in (0, 1)");
    // P(B <= k) is increasing in k: binary searches.
    let cdf = |k: u64| b.cdf(k);
    // l (1-based) = largest l in 1..=n with cdf(l - 1) <= alpha/2.
    if cdf(0) > alpha / 2.0 {
        return None;
    }
    let (mut lo, mut hi) = (1u64, n); // invariant: cdf(lo - 1) <= alpha/2
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        if cdf(mid - 1) <= alpha / 2.0 {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    let l = lo;
    // u (1-based) = smallest u in 1..=n with cdf(u - 1) >= 1 - alpha/2.
    if cdf(n - 1) < 1.0 - alpha / 2.0 {
        return None;
    }
    let (mut a, mut z) = (1u64, n); // invariant: cdf(z - 1) >= 1 - alpha/2
    while a < z {
        let mid = (a + z) / 2;
        if cdf(mid - 1) >= 1.0 - alpha / 2.0 {
            z = mid;
        } else {
            a = mid + 1;
        }
    }
    Some(((l - 1) as usize, (z - 1) as usize))
}

/// The distribution-free 95 % interval of the q-quantile of sorted values.
pub fn quantile_interval(sorted: &[f64], q: f64) -> Option<(f64, f64)> {
    quantile_interval_ranks(sorted.len() as u64, q, CONFIDENCE).map(|(l, u)| (sorted[l], sorted[u]))
}

/// What one target achieved on a prefix.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Achieved {
    /// `P(event)` or `field qQ`.
    pub target: String,
    pub estimate: Option<f64>,
    pub interval: Option<(f64, f64)>,
    pub half_width: Option<f64>,
    pub relative_half_width: Option<f64>,
    pub holds: bool,
}

fn judge(w: &Width, est: Option<f64>, iv: Option<(f64, f64)>, target: String) -> Achieved {
    let half = iv.map(|(a, b)| (b - a) / 2.0);
    let rel = match (half, est) {
        (Some(h), Some(e)) if e != 0.0 => Some(h / e.abs()),
        _ => None,
    };
    let holds = match (w.half_width, w.relative_half_width) {
        (Some(t), _) => half.is_some_and(|h| h <= t),
        (_, Some(t)) => rel.is_some_and(|r| r <= t),
        _ => false,
    };
    Achieved {
        target,
        estimate: est,
        interval: iv,
        half_width: half,
        relative_half_width: rel,
        holds,
    }
}

/// The columns of the rule for run_ids 0..len (None: not defined in that run).
#[derive(Clone, Debug, Default)]
pub struct PrefixData {
    /// Per run_id: present?
    pub present: Vec<bool>,
    /// Per event target: value per run_id.
    pub events: Vec<Vec<Option<bool>>>,
    /// Per quantile target: value per run_id (non-finite and null as None).
    pub quantiles: Vec<Vec<Option<f64>>>,
}

impl PrefixData {
    /// The number of leading run_ids present.
    pub fn complete_prefix(&self) -> u64 {
        self.present.iter().take_while(|p| **p).count() as u64
    }
}

/// The targets evaluated on rows 0..n.
pub fn evaluate(rule: &StopRule, data: &PrefixData, n: u64) -> Vec<Achieved> {
    let n = n as usize;
    let mut out = Vec::new();
    for (t, vals) in rule.events.iter().zip(&data.events) {
        let (mut hits, mut known) = (0u64, 0u64);
        for v in vals[..n].iter().flatten() {
            known += 1;
            hits += *v as u64;
        }
        let est = (known > 0).then(|| hits as f64 / known as f64);
        out.push(judge(
            &t.width,
            est,
            wilson(hits, known, Z95),
            format!("P({})", t.event),
        ));
    }
    for (t, vals) in rule.quantiles.iter().zip(&data.quantiles) {
        let mut v: Vec<f64> = vals[..n].iter().flatten().copied().collect();
        v.sort_by(f64::total_cmp);
        out.push(judge(
            &t.width,
            exact_quantile(&v, t.q),
            quantile_interval(&v, t.q),
            format!("{} q{}", t.field, t.q),
        ));
    }
    out
}

/// Where a campaign with a stop rule stands.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StopState {
    pub rule: String,
    /// Leading run_ids present in the directory.
    pub complete_prefix: u64,
    /// The stop point n (the result is run_ids 0..n), once determined.
    pub stop_at: Option<u64>,
    /// Every target held at the stop point (false: stopped at max_runs without them).
    pub targets_met: bool,
    /// The targets on the result (at the stop point, else on the complete prefix's last
    /// checkpoint).
    pub achieved: Vec<Achieved>,
    /// The checkpoint `achieved` was evaluated at (0: none reached yet).
    pub evaluated_at: u64,
}

/// Apply the rule to the data: the first checkpoint within the complete prefix where every
/// target holds, or max_runs.
pub fn state(rule: &StopRule, data: &PrefixData) -> StopState {
    let prefix = data.complete_prefix();
    let mut last = (0, Vec::new());
    for n in rule.checkpoints() {
        if n > prefix {
            break;
        }
        let a = evaluate(rule, data, n);
        let all = a.iter().all(|x| x.holds);
        if all || n == rule.max_runs {
            return StopState {
                rule: rule.describe(),
                complete_prefix: prefix,
                stop_at: Some(n),
                targets_met: all,
                achieved: a,
                evaluated_at: n,
            };
        }
        last = (n, a);
    }
    StopState {
        rule: rule.describe(),
        complete_prefix: prefix,
        stop_at: None,
        targets_met: false,
        achieved: last.1,
        evaluated_at: last.0,
    }
}

/// The `[stop]` rule of a recorded campaign spec text with its recorded overrides (status,
/// merge, plot read it back from the file metadata).
pub fn from_campaign_toml(
    text: &str,
    origin: &str,
    runs_override: Option<u64>,
) -> Result<Option<StopRule>, InputError> {
    let v: toml::Table = toml::from_str(text).map_err(|e| InputError::parse(origin, text, &e))?;
    let Some(stop) = v.get("stop") else {
        return Ok(None);
    };
    let events = crate::campaign::events::from_campaign_toml(text, origin)?;
    StopRule::parse(stop, &events, runs_override).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact coverage of the ranks: P(l <= B <= u - 1) for B ~ Binomial(n, q) is at least 95 %,
    /// and widening by one rank less on either side would fall short.
    #[test]
    fn quantile_ranks_have_the_stated_coverage() {
        for (n, q) in [
            (100u64, 0.5),
            (100, 0.9),
            (1000, 0.99),
            (200, 0.95),
            (300, 0.05),
        ] {
            let (l, u) = quantile_interval_ranks(n, q, 0.95).unwrap();
            let b = Binomial::new(q, n).unwrap();
            let (l1, u1) = (l as u64 + 1, u as u64 + 1);
            // x_(l1) <= xi <= x_(u1)  <=>  l1 <= B' ... coverage = P(B <= u1 - 1) - P(B <= l1 - 1).
            let cov = b.cdf(u1 - 1) - if l1 >= 1 { b.cdf(l1 - 1) } else { 0.0 };
            let lower_tail = b.cdf(l1 - 1);
            let upper_tail = 1.0 - b.cdf(u1 - 1);
            assert!(cov >= 0.95 - 1e-12, "n {n} q {q}: coverage {cov}");
            assert!(lower_tail <= 0.025 + 1e-12 && upper_tail <= 0.025 + 1e-12);
            // Tight: one rank further in on the low side breaks the tail bound.
            assert!(b.cdf(l1) > 0.025, "n {n} q {q}: l not the largest");
        }
        // 59 values cannot bound the 0.95-quantile from above (P(B = 59) = 0.95^59 = 4.8 %);
        // n = 5 cannot bound the median at 95 % (P(B = 0) = 1/32 > 2.5 %).
        assert_eq!(quantile_interval_ranks(59, 0.95, 0.95), None);
        assert_eq!(quantile_interval_ranks(5, 0.5, 0.95), None);
        assert!(quantile_interval_ranks(6, 0.5, 0.95).is_some());
    }

    /// The interval covers the true quantile of a known distribution (uniform on (0, 1): the
    /// q-quantile is q) in at least 95 % of seeded replications, to within the replication
    /// count's sampling error: 4000 replications, standard error sqrt(0.95 * 0.05 / 4000) =
    /// 0.0034, so the bound 0.95 - 4 * 0.0034 = 0.936 fails a true coverage below it with
    /// probability under 1e-4.
    #[test]
    fn quantile_interval_covers_a_known_quantile() {
        let mut st = 99u64;
        for (n, q) in [(200usize, 0.5), (400, 0.9), (1000, 0.99)] {
            let reps = 4000;
            let mut cover = 0;
            for _ in 0..reps {
                let mut v: Vec<f64> = (0..n)
                    .map(|_| crate::rng::unit_f64(crate::rng::splitmix64(&mut st)))
                    .collect();
                v.sort_by(f64::total_cmp);
                let (a, b) = quantile_interval(&v, q).unwrap();
                cover += (a <= q && q <= b) as u32;
            }
            let c = cover as f64 / reps as f64;
            assert!(c >= 0.936, "n {n} q {q}: coverage {c}");
        }
    }

    fn rule(text: &str) -> Result<StopRule, InputError> {
        let events = vec![Event::parse("brk", "tension_margin < 0").unwrap()];
        let v: toml::Value = toml::from_str::<toml::Table>(text).unwrap()["stop"].clone();
        StopRule::parse(&v, &events, None)
    }

    #[test]
    fn stop_tables_are_checked() {
        let r = rule(
            "[stop]\ncheck_every = 100\nmax_runs = 1050\nevents.brk = { half_width = 0.01 }\n",
        )
        .unwrap();
        assert_eq!(r.checkpoints().collect::<Vec<_>>().last(), Some(&1050));
        assert_eq!(r.checkpoints().next(), Some(100));
        for (t, path, rule_) in [
            ("[stop]\ncheck_every = 0\nmax_runs = 10\nevents.brk = { half_width = 0.1 }", "stop.check_every", "must lie"),
            ("[stop]\ncheck_every = 5\nmax_runs = 10\nevents.other = { half_width = 0.1 }", "stop.events.other", "names no event"),
            ("[stop]\ncheck_every = 5\nmax_runs = 10\nevents.brk = { half_width = 0.1, relative_half_width = 0.2 }", "stop.events.brk", "exactly one"),
            ("[stop]\ncheck_every = 5\nmax_runs = 10\nevents.brk = { half_width = -0.1 }", "stop.events.brk", "> 0"),
            ("[stop]\ncheck_every = 5\nmax_runs = 10\nquantiles = [{ field = \"status\", q = 0.5, half_width = 1.0 }]", "stop.quantiles.0.field", "numeric"),
            ("[stop]\ncheck_every = 5\nmax_runs = 10\nquantiles = [{ field = \"tension_margin\", q = 1.5, half_width = 1.0 }]", "stop.quantiles.0.q", "(0, 1)"),
            ("[stop]\ncheck_every = 5\nmax_runs = 10", "stop", "at least one target"),
        ] {
            let e = rule(t).unwrap_err();
            assert_eq!(e.path, path, "{t}: {e}");
            assert!(e.rule.contains(rule_), "{t}: {e}");
        }
    }
}
