//! What a finished (or already complete) campaign reports, and its rendering as text.

use std::path::PathBuf;
use std::time::Duration;

use crate::campaign::manifest::Manifest;
use crate::campaign::naming::{Kind, Shard};
use crate::campaign::stats::CampaignStats;
use crate::campaign::stop::StopState;

/// What a finished (or already complete) campaign reports.
#[derive(Clone, Debug)]
pub struct Report {
    pub dir: PathBuf,
    pub kind: Kind,
    pub shard: Shard,
    /// Runs evaluated by this process.
    pub ran: u64,
    /// Runs of this shard found done before starting.
    pub already_done: u64,
    /// Nothing was run: the directory already held every run of this shard.
    pub was_complete: bool,
    pub stats: CampaignStats,
    pub manifest: Manifest,
    pub elapsed: Duration,
    pub warnings: Vec<String>,
    /// With `[stop]`: where the rule stands on the directory's complete prefix.
    pub stop: Option<StopState>,
    /// A rare-event campaign's estimate (subset: once its levels have finished).
    pub rare: Option<crate::rare::campaign::RareResult>,
}

impl Report {
    pub fn render(&self) -> String {
        let what = match self.kind {
            Kind::Runs => "campaign",
            Kind::Inputs => "dry run (sampled inputs only)",
        };
        let mut title = format!(
            "{what} {} (spec {}), shard {}, in {}",
            self.manifest.campaign_name,
            &self.manifest.spec_hash[..8],
            self.shard,
            self.dir.display()
        );
        if self.was_complete {
            title.push_str(
                "\nalready complete: nothing to run (the rows are identical whatever the run)",
            );
        } else {
            let secs = self.elapsed.as_secs_f64();
            let did = match self.kind {
                Kind::Runs => "ran",
                Kind::Inputs => "sampled",
            };
            title.push_str(&format!(
                "\n{did} {} runs in {:.1} s ({:.1} runs/s); {} were already done",
                self.ran,
                secs,
                if secs > 0.0 {
                    self.ran as f64 / secs
                } else {
                    0.0
                },
                self.already_done
            ));
        }
        if self.kind == Kind::Inputs {
            let refused = self
                .stats
                .status_counts
                .get("refused")
                .copied()
                .unwrap_or(0);
            return format!(
                "{title}\nsampled {} runs; {} draws refused by the model (see the error column)\n",
                self.stats.rows, refused
            );
        }
        let mut out = self.stats.render(&title);
        if let Some(st) = &self.stop {
            out.push_str(&render_stop(st));
        }
        if let Some(r) = &self.rare {
            out.push_str(&r.render());
        }
        out
    }
}

/// The stop rule's lines of a summary: the rule, the stop point and the achieved intervals.
pub fn render_stop(st: &StopState) -> String {
    let mut s = format!("adaptive stopping: {}\n", st.rule);
    match st.stop_at {
        Some(n) if st.targets_met => s.push_str(&format!(
            "stopped at {n} runs: every target holds (the result is run_ids 0..{n}; later rows are outside it)\n"
        )),
        Some(n) => s.push_str(&format!(
            "stopped at max_runs = {n} without meeting every target\n"
        )),
        None => s.push_str(&format!(
            "not stopped yet: complete prefix {} runs, last checkpoint {}\n",
            st.complete_prefix, st.evaluated_at
        )),
    }
    for a in &st.achieved {
        let iv = a
            .interval
            .map_or("n/a".to_string(), |(x, y)| format!("[{x:.6}, {y:.6}]"));
        s.push_str(&format!(
            "  {}: estimate {}, 95% interval {iv}, half-width {}, relative {} ({})\n",
            a.target,
            a.estimate.map_or("n/a".into(), |e| format!("{e:.6}")),
            a.half_width.map_or("n/a".into(), |h| format!("{h:.6}")),
            a.relative_half_width
                .map_or("n/a".into(), |r| format!("{r:.4}")),
            if a.holds { "holds" } else { "not yet" }
        ));
    }
    s
}
