//! The Parquet file-metadata keys (footer key-value pairs) that airdrop-mc writes and reads: one
//! table, as `summary_fields!` is for the summary. Every writer and reader names a key through
//! these constants, and docs/campaigns.md carries [`markdown_table`] (a test checks it), so a key
//! cannot be spelled two ways.

/// One file-metadata key: its name, the files that carry it, and what its value holds.
pub struct MetadataKey {
    pub key: &'static str,
    pub files: &'static str,
    pub meaning: &'static str,
}

macro_rules! file_metadata_keys {
    ($($name:ident = $key:literal, $files:literal, $meaning:literal;)*) => {
        $(
            #[doc = $meaning]
            pub const $name: &str = $key;
        )*
        /// Every key, in the order of the docs table.
        pub const ALL: &[MetadataKey] = &[
            $(MetadataKey { key: $key, files: $files, meaning: $meaning },)*
        ];
    };
}

file_metadata_keys! {
    SCHEMA_VERSION = "airdrop.schema_version", "parts, manifests",
        "Version of the campaign row schema (1).";
    KIND = "airdrop.kind", "parts, manifests, sensitivity tables",
        "What the rows are: `runs`, `inputs` (a dry run) or `sensitivity`.";
    CAMPAIGN_NAME = "airdrop.campaign_name", "parts, manifests",
        "`campaign.name` of the spec.";
    CAMPAIGN_ORIGIN = "airdrop.campaign_origin", "parts, manifests",
        "The spec file's path as given on the command line.";
    CAMPAIGN_SPEC = "airdrop.campaign_spec", "parts, manifests",
        "The campaign file exactly as given (TOML).";
    SPEC_HASH = "airdrop.spec_hash", "parts, manifests, kept traces",
        "Hash of the campaign's definition: parts of one campaign share it (`--resume`, `merge` and `status` check it); a kept trace: the campaign it belongs to.";
    BASE_SCENARIO = "airdrop.base_scenario", "parts, manifests",
        "The resolved base scenario as TOML, `--set` values applied.";
    DISPERSED = "airdrop.dispersed", "parts, manifests",
        "JSON: path, column, unit and distribution of each dispersed input.";
    SAMPLER = "airdrop.sampler", "parts, manifests, sensitivity tables",
        "The sampler's name (`random`, `lhs`, `sobol`, `grid`, `saltelli`, `subset`, `importance`).";
    RUNS = "airdrop.runs", "parts, manifests",
        "Runs in the campaign (the spec's count or `--runs`).";
    OVERRIDES = "airdrop.overrides", "parts, manifests",
        "JSON: `runs` and `set` from the command line.";
    SEED = "airdrop.seed", "parts, manifests, traces",
        "The campaign's master seed (a trace: the run's seed).";
    SHARD = "airdrop.shard", "parts, manifests, merged files",
        "The shard, `K/N` (`merged` in a file `airdrop merge` wrote).";
    ENGINE_VERSION = "airdrop.engine_version", "parts, manifests, traces",
        "The airdrop-mc version that wrote the file.";
    GIT_REVISION = "airdrop.git_revision", "parts, manifests",
        "The commit the binary was built from, `-dirty` if the tree had changes.";
    SALTELLI = "airdrop.saltelli", "parts, manifests (saltelli sampler)",
        "JSON: the Saltelli design (base points, inputs, second order, runs per base point, order), which the Sobol' analysis checks.";
    ROWS_SHA256 = "airdrop.rows_sha256", "parts, manifests, merged files",
        "SHA-256 of the rows (each column's name, type and decoded values), checked by `status`, `merge`, `compare`, `rerun` and `--resume`.";
    MANIFEST = "airdrop.manifest", "manifests",
        "JSON: the shard's parts, their row counts and whether the shard is complete.";
    MERGED_PARTS = "airdrop.merged_parts", "merged files",
        "How many parts `airdrop merge` joined.";
    SCENARIO = "airdrop.scenario", "traces",
        "The run's scenario as TOML.";
    SUMMARY = "airdrop.summary", "traces",
        "The run's summary, its `simulate --json` object.";
    RUN_ID = "airdrop.run_id", "kept and rerun traces",
        "The run's run_id in its campaign.";
    TRACE_EVERY_STEPS = "airdrop.trace_every_steps", "kept traces",
        "`output.trace_every_steps`: every N-th integration step was kept.";
    BOOTSTRAP_REPLICATES = "airdrop.bootstrap_replicates", "sensitivity tables",
        "Bootstrap replicates behind the intervals.";
    BOOTSTRAP_SEED = "airdrop.bootstrap_seed", "sensitivity tables",
        "Seed of the bootstrap resampling.";
}

/// The docs table of every key (docs/campaigns.md contains it verbatim).
pub fn markdown_table() -> String {
    let mut s = String::from("| key | in | value |\n|---|---|---|\n");
    for k in ALL {
        s.push_str(&format!("| `{}` | {} | {} |\n", k.key, k.files, k.meaning));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_unique_and_prefixed() {
        let mut seen = std::collections::BTreeSet::new();
        for k in ALL {
            assert!(k.key.starts_with("airdrop."), "{}", k.key);
            assert!(seen.insert(k.key), "{} twice", k.key);
        }
    }
}
