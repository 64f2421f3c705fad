//! The names of a campaign directory's files, made and parsed in one place (this file imports
//! nothing of the crate):
//!
//! ```text
//! DIR/part-<hash8>-s<K>of<N>-<first_run_id>.parquet    rows (dry runs: inputs-...)
//! DIR/_manifest-<kind>-<hash8>-s<K>of<N>.parquet       a shard's manifest
//! DIR/.lock-<kind>-<hash8>-s<K>of<N>                   a shard writer's lock
//! DIR.traces/run-<run_id>.parquet                      a kept trace, beside DIR
//! ../.<DIR>.<name>.tmp-<pid>, DIR/.<name>.tmp-<pid>     a writer's temporary file, where the
//!                                                       filesystem has no unnamed files
//! ```
//!
//! `<kind>` is `part` or `inputs`; `<hash8>` the spec hash's first 8 hex digits. A leading `_`
//! hides a file from the dataset readers that honour it (pyarrow, pandas, Spark); polars reads
//! every non-empty file below DIR, so DIR holds only files of the parts' schema (the manifests
//! are zero-row parts) and an empty lock.

/// What a directory's files hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Run results (`part-*`).
    Runs,
    /// `--dry-run`: sampled inputs only (`inputs-*`).
    Inputs,
}

impl Kind {
    pub fn prefix(self) -> &'static str {
        match self {
            Kind::Runs => "part",
            Kind::Inputs => "inputs",
        }
    }
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Runs => "runs",
            Kind::Inputs => "inputs",
        }
    }
}

/// `--shard K/N`: this process runs the run_ids with run_id % N == K - 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: u64,
    pub n: u64,
}

impl Shard {
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    pub fn parse(text: &str) -> Result<Shard, String> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| "expected K/N, e.g. 2/3".to_string())?;
        let k: u64 = k.trim().parse().map_err(|_| "K must be a whole number")?;
        let n: u64 = n.trim().parse().map_err(|_| "N must be a whole number")?;
        if n == 0 || k == 0 || k > n {
            return Err("needs 1 <= K <= N".to_string());
        }
        Ok(Shard { k, n })
    }

    pub fn contains(&self, run_id: u64) -> bool {
        run_id % self.n == self.k - 1
    }

    /// Number of run_ids of this shard among 0..runs.
    pub fn len(&self, runs: u64) -> u64 {
        let first = self.k - 1;
        if runs <= first {
            0
        } else {
            (runs - first - 1) / self.n + 1
        }
    }

    /// The j-th run_id of this shard.
    pub fn run_id(&self, j: u64) -> u64 {
        self.k - 1 + j * self.n
    }

    pub fn tag(&self) -> String {
        format!("s{}of{}", self.k, self.n)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// A parsed part file name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartName {
    pub kind: Kind,
    pub hash8: String,
    pub shard: Shard,
    pub first_run_id: u64,
}

impl PartName {
    pub fn file_name(&self) -> String {
        format!(
            "{}-{}-{}-{:010}.parquet",
            self.kind.prefix(),
            self.hash8,
            self.shard.tag(),
            self.first_run_id
        )
    }

    pub fn parse(name: &str) -> Option<PartName> {
        let stem = name.strip_suffix(".parquet")?;
        let (kind, rest) = if let Some(r) = stem.strip_prefix("part-") {
            (Kind::Runs, r)
        } else {
            (Kind::Inputs, stem.strip_prefix("inputs-")?)
        };
        let mut it = rest.splitn(3, '-');
        let hash8 = it.next()?.to_string();
        let shard = it.next()?;
        let first_run_id = it.next()?.parse().ok()?;
        let (k, n) = shard.strip_prefix('s')?.split_once("of")?;
        let shard = Shard {
            k: k.parse().ok()?,
            n: n.parse().ok()?,
        };
        if hash8.len() != 8 || shard.k == 0 || shard.k > shard.n {
            return None;
        }
        Some(PartName {
            kind,
            hash8,
            shard,
            first_run_id,
        })
    }
}

/// Manifests are named `_manifest-<kind>-<hash8>-s<K>of<N>.parquet`: the leading `_` hides them
/// from the dataset readers that honour it (pyarrow, pandas, Spark), and they are Parquet files
/// with the parts' schema and no rows, so the readers that take every file below a directory
/// (polars) or the `DIR/*.parquet` glob (DuckDB) read them as zero rows.
pub const MANIFEST_PREFIX: &str = "_manifest-";

/// The file name of a shard's manifest.
pub fn manifest_file_name(kind: Kind, hash8: &str, shard: Shard) -> String {
    format!(
        "{MANIFEST_PREFIX}{}-{hash8}-{}.parquet",
        kind.prefix(),
        shard.tag()
    )
}

/// The kind, spec hash and shard of a manifest's file name (`first_run_id` 0).
pub fn parse_manifest_name(name: &str) -> Option<PartName> {
    let tag = name
        .strip_prefix(MANIFEST_PREFIX)?
        .strip_suffix(".parquet")?;
    // The part-name parser: the same fields without the first run_id.
    PartName::parse(&format!("{tag}-0.parquet"))
}

/// The file name of a shard writer's lock.
pub fn lock_file_name(kind: Kind, hash8: &str, shard: Shard) -> String {
    format!(".lock-{}-{hash8}-{}", kind.prefix(), shard.tag())
}

/// The kind and shard of a lock file name `.lock-<kind>-<hash8>-s<K>of<N>`.
pub fn parse_lock_name(name: &str) -> Option<(Kind, Shard)> {
    let rest = name.strip_prefix(".lock-")?;
    let pn = PartName::parse(&format!("{rest}-0.parquet"))?;
    Some((pn.kind, pn.shard))
}

/// What [`traces_dir`] appends to the campaign directory's name.
pub const TRACES_SUFFIX: &str = ".traces";

/// The directory of a campaign's kept traces, `DIR.traces` beside DIR: outside DIR because
/// polars reads every non-empty file below a directory, hidden or not, and needs one schema (a
/// trace has other columns). A DIR without a last component (`.`, `a/..`) is named by its
/// canonical path.
pub fn traces_dir(dir: &std::path::Path) -> std::path::PathBuf {
    let named = match dir.file_name() {
        Some(_) => dir.to_path_buf(),
        None => std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf()),
    };
    let mut name = named.file_name().unwrap_or_default().to_os_string();
    name.push(TRACES_SUFFIX);
    named.with_file_name(name)
}

/// The file name of a kept trace (in [`traces_dir`]).
pub fn trace_file_name(run_id: u64) -> String {
    format!("run-{run_id}.parquet")
}

/// The run_id of a kept trace's file name.
pub fn parse_trace_name(name: &str) -> Option<u64> {
    name.strip_suffix(".parquet")?
        .strip_prefix("run-")?
        .parse()
        .ok()
}

/// Is `name` a writer's temporary file (`.<name>.tmp-<pid>`)? The final name it will get.
pub fn temporary_target(name: &str) -> Option<&str> {
    let (target, _pid) = name.split_once(".tmp-")?;
    Some(target.strip_prefix('.').unwrap_or(target))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_back() {
        let shard = Shard { k: 2, n: 3 };
        let pn = PartName {
            kind: Kind::Inputs,
            hash8: "0123abcd".into(),
            shard,
            first_run_id: 41,
        };
        assert_eq!(PartName::parse(&pn.file_name()), Some(pn));
        let m = manifest_file_name(Kind::Runs, "0123abcd", shard);
        let parsed = parse_manifest_name(&m).unwrap();
        assert_eq!(
            (parsed.kind, parsed.hash8.as_str(), parsed.shard),
            (Kind::Runs, "0123abcd", shard)
        );
        assert_eq!(
            parse_lock_name(&lock_file_name(Kind::Inputs, "0123abcd", shard)),
            Some((Kind::Inputs, shard))
        );
        assert_eq!(parse_trace_name(&trace_file_name(7)), Some(7));
        assert_eq!(
            temporary_target(".run-7.parquet.tmp-123"),
            Some("run-7.parquet")
        );
        assert_eq!(temporary_target("run-7.parquet"), None);
    }

    /// The traces directory is named after the campaign directory, beside it, however DIR is
    /// written.
    #[test]
    fn kept_traces_are_beside_the_directory() {
        use std::path::Path;
        assert_eq!(
            traces_dir(Path::new("out/sweep")),
            Path::new("out/sweep.traces")
        );
        assert_eq!(
            traces_dir(Path::new("out/sweep/")),
            Path::new("out/sweep.traces")
        );
        assert_eq!(traces_dir(Path::new("sweep")), Path::new("sweep.traces"));
        let cwd = std::env::current_dir().unwrap().canonicalize().unwrap();
        let mut name = cwd.file_name().unwrap().to_os_string();
        name.push(".traces");
        assert_eq!(traces_dir(Path::new(".")), cwd.with_file_name(&name));
        let parent_of = cwd.join("src").join("..");
        assert_eq!(traces_dir(&parent_of), cwd.with_file_name(&name));
    }
}
