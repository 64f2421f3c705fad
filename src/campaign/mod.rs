//! Monte Carlo campaigns: a spec (`campaigns/*-dispersion.toml`) disperses scenario inputs by
//! dotted path; samplers give every run its inputs from (campaign seed, run_id) alone; the runner
//! evaluates runs in parallel and streams one row per run into Parquet parts; resume and shards
//! work out the missing run_ids from the parts themselves. See docs/campaigns.md.

pub mod checksum;
pub mod collect;
pub mod compare;
pub mod dirlock;
pub mod dist;
pub mod events;
pub mod output;
pub mod runner;
pub mod saltelli;
pub mod sampling;
pub mod spec;
pub mod stats;
pub mod stop;
pub mod test_hooks;

pub use output::{Kind, Row, Shard};
pub use runner::{run_campaign, CampaignError, Engine, Options, Physics, Report};
pub use spec::CampaignSpec;
