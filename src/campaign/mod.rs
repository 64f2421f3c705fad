//! Monte Carlo campaigns: a spec (`campaigns/*-dispersion.toml`) disperses scenario inputs by
//! dotted path; samplers give every run its inputs from (campaign seed, run_id) alone; the runner
//! evaluates runs in parallel and streams one row per run into Parquet parts; resume and shards
//! work out the missing run_ids from the parts themselves. See docs/campaigns.md.

pub mod checksum;
pub mod collect;
pub mod compare;
pub mod dim;
pub mod dirlock;
pub mod dist;
pub mod engine;
pub mod events;
pub mod executor;
pub mod listing;
pub mod manifest;
pub mod naming;
pub mod normal;
pub mod options;
pub mod output;
pub mod report;
pub mod resume;
pub mod runner;
pub mod saltelli;
pub mod sampling;
pub mod spec;
pub mod stats;
pub mod stop;
pub mod stop_reader;
pub mod test_hooks;
pub mod unit_cube;

pub use engine::{Engine, Physics};
pub use naming::{Kind, Shard};
pub use options::Options;
pub use output::Row;
pub use report::Report;
pub use runner::run_campaign;
pub use spec::CampaignSpec;
