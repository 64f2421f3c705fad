//! What a campaign directory holds: every entry, classified once by its name (see
//! [`crate::campaign::naming`]). The runner (before running, and to resume), the shard locks,
//! `status`, `merge`, `rerun`, `plot`, the sensitivity analysis and the Python package all read a
//! directory through [`list_dir`]; what each then accepts or refuses is theirs.

use std::io;
use std::path::{Path, PathBuf};

use crate::campaign::naming::{
    parse_lock_name, parse_manifest_name, parse_trace_name, temporary_target, traces_dir, Kind,
    PartName, Shard, TRACES_SUFFIX,
};
use crate::output::atomic;

/// The files of a campaign directory, classified; each list in name order.
#[derive(Clone, Debug, Default)]
pub struct DirListing {
    /// Part files with parseable names (rows of runs or of a dry run's inputs).
    pub parts: Vec<(PathBuf, PartName)>,
    /// Shard manifests (zero-row Parquet; `first_run_id` 0).
    pub manifests: Vec<(PathBuf, PartName)>,
    /// Shard writers' lock files, with their kind and shard.
    pub locks: Vec<(PathBuf, Kind, Shard)>,
    /// Temporary files of a writer in DIR (`.<name>.tmp-<pid>`) or, where the filesystem has no
    /// unnamed files, beside it (`../.<DIR>.<name>.tmp-<pid>`), with the name each would get.
    pub tmp: Vec<(PathBuf, String)>,
    /// Kept traces `DIR.traces/run-<id>.parquet`, with their run_id.
    pub traces: Vec<(PathBuf, u64)>,
    /// Temporary traces (a killed worker's: `DIR.traces/.run-<id>.parquet.tmp-<pid>`, or beside
    /// DIR.traces), with their run_id.
    pub trace_tmp: Vec<(PathBuf, u64)>,
    /// Other `*.parquet` files (not ours).
    pub foreign: Vec<PathBuf>,
}

impl DirListing {
    /// The result parts (`part-*`) of the campaign whose spec hash begins with `hash8`.
    pub fn runs_of(&self, hash8: &str) -> Vec<PathBuf> {
        self.parts
            .iter()
            .filter(|(_, pn)| pn.kind == Kind::Runs && pn.hash8 == hash8)
            .map(|(p, _)| p.clone())
            .collect()
    }

    /// The parts of `kind`, whatever their campaign.
    pub fn parts_of_kind(&self, kind: Kind) -> Vec<PathBuf> {
        self.parts
            .iter()
            .filter(|(_, pn)| pn.kind == kind)
            .map(|(p, _)| p.clone())
            .collect()
    }

    /// Every complete `*.parquet` file of DIR (parts, manifests, foreign files), in name order:
    /// what a reader of the `DIR/*.parquet` glob sees.
    pub fn parquet_files(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = self
            .parts
            .iter()
            .chain(&self.manifests)
            .map(|(p, _)| p.clone())
            .chain(self.foreign.iter().cloned())
            .collect();
        v.sort();
        v
    }
}

/// Read and classify the entries of `dir` and of its `DIR.traces/` beside it (absent: no
/// traces).
pub fn list_dir(dir: &Path) -> io::Result<DirListing> {
    let mut out = DirListing::default();
    for (p, name) in sorted_entries(dir)? {
        if let Some(target) = temporary_target(&name) {
            out.tmp.push((p, target.to_string()));
        } else if let Some(pn) = parse_manifest_name(&name) {
            out.manifests.push((p, pn));
        } else if let Some((kind, shard)) = parse_lock_name(&name) {
            out.locks.push((p, kind, shard));
        } else if name.starts_with('_') {
            // Hidden by the dataset convention.
        } else if name.ends_with(".parquet") && p.is_file() {
            match PartName::parse(&name) {
                Some(pn) => out.parts.push((p, pn)),
                None => out.foreign.push(p),
            }
        }
    }
    // Staged beside DIR by a writer without unnamed files (`../.<DIR>.<name>.tmp-<pid>`); those
    // of DIR.traces are its own (`../.<DIR>.traces.<name>...`).
    let traces = traces_dir(dir);
    let traces_prefix = format!("{}.", TRACES_SUFFIX.trim_start_matches('.'));
    out.tmp.extend(
        atomic::staged_outside(dir)
            .into_iter()
            .filter(|(_, target)| !target.starts_with(&traces_prefix)),
    );
    out.trace_tmp.extend(
        atomic::staged_outside(&traces)
            .into_iter()
            .filter_map(|(p, target)| Some((p, parse_trace_name(&target)?))),
    );
    if traces.is_dir() {
        for (p, name) in sorted_entries(&traces)? {
            match temporary_target(&name) {
                Some(target) => {
                    if let Some(id) = parse_trace_name(target) {
                        out.trace_tmp.push((p, id));
                    }
                }
                None => {
                    if let Some(id) = parse_trace_name(&name) {
                        out.traces.push((p, id));
                    }
                }
            }
        }
    }
    Ok(out)
}

/// The entries of `dir` with their names (not UTF-8: an empty name, which nothing matches),
/// sorted by path.
fn sorted_entries(dir: &Path) -> io::Result<Vec<(PathBuf, String)>> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    Ok(entries
        .into_iter()
        .map(|p| {
            let name = p
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("")
                .to_string();
            (p, name)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::naming::{lock_file_name, manifest_file_name, trace_file_name};

    #[test]
    fn every_kind_of_entry_is_classified() {
        let dir = std::env::temp_dir().join(format!("airdrop-listing-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let _ = std::fs::remove_dir_all(traces_dir(&dir));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::create_dir_all(traces_dir(&dir)).unwrap();
        let shard = Shard { k: 1, n: 2 };
        let part = PartName {
            kind: Kind::Runs,
            hash8: "0123abcd".into(),
            shard,
            first_run_id: 0,
        }
        .file_name();
        let manifest = manifest_file_name(Kind::Runs, "0123abcd", shard);
        let lock = lock_file_name(Kind::Runs, "0123abcd", shard);
        let names = [
            part.clone(),
            manifest,
            lock,
            format!(".{part}.tmp-99"),
            "notes.parquet".to_string(),
            "spec.toml".to_string(),
        ];
        for n in &names {
            std::fs::write(dir.join(n), b"").unwrap();
        }
        let traces = traces_dir(&dir);
        std::fs::write(traces.join(trace_file_name(4)), b"").unwrap();
        std::fs::write(traces.join(format!(".{}.tmp-7", trace_file_name(6))), b"").unwrap();
        // Staged beside DIR and beside DIR.traces (a writer without unnamed files).
        let beside = |target: &str| {
            let d = dir.file_name().unwrap().to_string_lossy();
            dir.with_file_name(format!(".{d}.{target}.tmp-5"))
        };
        let part9 = PartName {
            kind: Kind::Runs,
            hash8: "0123abcd".into(),
            shard,
            first_run_id: 9,
        }
        .file_name();
        std::fs::write(beside(&part9), b"").unwrap();
        std::fs::write(beside(&format!("traces.{}", trace_file_name(8))), b"").unwrap();
        let l = list_dir(&dir).unwrap();
        let _ = std::fs::remove_file(beside(&part9));
        let _ = std::fs::remove_file(beside(&format!("traces.{}", trace_file_name(8))));
        assert_eq!(l.parts.len(), 1);
        assert_eq!(l.manifests.len(), 1);
        assert_eq!(l.locks.len(), 1);
        assert_eq!(l.tmp.len(), 2);
        assert_eq!(l.tmp[0].1, part);
        assert_eq!(l.tmp[1], (beside(&part9), part9.clone()));
        assert_eq!(l.foreign, vec![dir.join("notes.parquet")]);
        assert_eq!(l.traces.len(), 1);
        assert_eq!(l.traces[0].1, 4);
        let mut trace_tmp: Vec<u64> = l.trace_tmp.iter().map(|(_, id)| *id).collect();
        trace_tmp.sort();
        assert_eq!(trace_tmp, [6, 8]);
        assert_eq!(l.runs_of("0123abcd"), vec![dir.join(&part)]);
        assert!(l.runs_of("ffffffff").is_empty());
        assert_eq!(l.parquet_files().len(), 3);
        let _ = std::fs::remove_dir_all(&dir);
        let _ = std::fs::remove_dir_all(traces_dir(&dir));
    }
}
