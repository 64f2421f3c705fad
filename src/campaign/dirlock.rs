//! One writer per shard, one shard count per directory.
//!
//! Every `airdrop run` into a directory first takes an exclusive advisory lock on the directory
//! itself (no file is created for it), and under it decides whether it may write:
//! - a live process holding this shard's lock (`.lock-<kind>-<hash8>-s<K>of<N>`) refuses it;
//! - a live lock of the other kind (a dry run beside a real run) refuses it;
//! - parts, manifests or a live shard lock with another shard count N refuse it (rows of
//!   `--shard 1/2` and `--shard 1/3` overlap: both would write run_id 0), and so does a live
//!   shard lock of the other kind (a dry run beside a real run);
//! - only then, and only if it has runs to write, does it create and lock its shard's lock
//!   file, and release the directory. A refused run leaves nothing behind.
//!
//! The locks are `flock`s: the OS releases them when the process ends, even on SIGKILL, so a
//! lock file left by a killed run is stale (nobody holds it) and is reused.

use std::fs::File;
use std::path::Path;

use crate::campaign::listing::list_dir;
use crate::campaign::naming::{lock_file_name, Kind, Shard};
use crate::campaign::spec::CampaignSpec;
use crate::error::{Error, InputError, Result};

/// How to recover a directory that already mixes shard counts (also in docs/campaigns.md).
pub const MIXED_RECOVERY: &str = "a directory holds one shard count; to recover, move the \
     files of one count (part-*-s*of<N>-*.parquet, _manifest-*-s*of<N>.parquet) into a directory of \
     their own and resume each, or `airdrop merge DIR --out FILE` (outside DIR): a run's row \
     depends only on the seed and its run_id, so overlapping rows are identical and merge keeps \
     one of each";

/// The directory's lock, held while a writer decides (released on drop).
pub struct DirGuard {
    _dir: File,
}

/// Lock `dir` itself (blocking: the holder only scans, then takes its shard lock).
pub fn lock_dir(dir: &Path) -> Result<DirGuard> {
    let f = File::open(dir).map_err(|e| Error::io("cannot open the output directory", dir, e))?;
    f.lock()
        .map_err(|e| Error::io("cannot lock the output directory", dir, e))?;
    Ok(DirGuard { _dir: f })
}

/// Is the lock file at `path` held by a live process? (A file that cannot be opened is not.)
fn held(path: &Path) -> bool {
    match File::options().write(true).open(path) {
        Ok(f) => matches!(f.try_lock(), Err(std::fs::TryLockError::WouldBlock)),
        Err(_) => false,
    }
}

fn refuse(dir: &Path, rule: String) -> Error {
    InputError::new(format!("output directory {}", dir.display()), "", rule).into()
}

/// Under the directory lock: refuse when another process runs this shard, or when the
/// directory holds (or a live writer is writing) another shard count.
pub fn check(dir: &Path, spec: &CampaignSpec, kind: Kind, shard: Shard) -> Result<()> {
    let own = dir.join(lock_file_name(kind, spec.hash8(), shard));
    if held(&own) {
        return Err(refuse(
            dir,
            format!("another airdrop process is running shard {shard} of this campaign here"),
        ));
    }
    let io = |e| Error::io("reading", dir, e);
    let other_count = |n: u64, what: &Path| {
        refuse(
            dir,
            format!(
                "holds {} of shard count {n}, and this run is --shard {shard} (count {}): {MIXED_RECOVERY}",
                what.display(),
                shard.n
            ),
        )
    };
    let listing = list_dir(dir).map_err(io)?;
    for (path, pn) in listing.parts.iter().chain(&listing.manifests) {
        if pn.shard.n != shard.n {
            return Err(other_count(pn.shard.n, path));
        }
    }
    for (p, k, s) in &listing.locks {
        // Before its first part, a live writer of the other kind shows only its lock.
        if *k != kind && held(p) {
            return Err(refuse(
                dir,
                format!(
                    "another airdrop process is writing {} here, and this run writes {}: \
                     a dry run and a real run need separate directories",
                    k.as_str(),
                    kind.as_str()
                ),
            ));
        }
        if s.n != shard.n && held(p) {
            return Err(refuse(
                dir,
                format!(
                    "another airdrop process is writing shard {s} here, and this run is \
                     --shard {shard}: a directory holds one shard count"
                ),
            ));
        }
    }
    Ok(())
}

/// Create and lock this shard's lock file (called under the directory lock, after [`check`]).
pub fn lock_shard(dir: &Path, spec: &CampaignSpec, kind: Kind, shard: Shard) -> Result<File> {
    let path = dir.join(lock_file_name(kind, spec.hash8(), shard));
    let lock = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io("cannot write in the output directory", dir, e))?;
    match lock.try_lock() {
        Ok(()) => Ok(lock),
        Err(std::fs::TryLockError::WouldBlock) => Err(refuse(
            dir,
            format!("another airdrop process is running shard {shard} of this campaign here"),
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(Error::io("cannot lock", path, e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dry run started while a real run had written nothing but its lock went ahead and put an
    /// inputs part beside the real run's parts, which then refused its own directory.
    #[test]
    fn dry_run_beside_a_real_run_before_its_first_part_is_refused() {
        let dir = std::env::temp_dir().join(format!("airdrop-dirlock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let spec = CampaignSpec::builtin().unwrap();
        let real = lock_shard(&dir, &spec, Kind::Runs, Shard::WHOLE).unwrap();
        let e = check(&dir, &spec, Kind::Inputs, Shard::WHOLE).unwrap_err();
        assert!(e.to_string().contains("a dry run and a real run"), "{e}");
        drop(real);
        // And the other way round; a lock nobody holds any more refuses nothing.
        check(&dir, &spec, Kind::Inputs, Shard::WHOLE).unwrap();
        let dry = lock_shard(&dir, &spec, Kind::Inputs, Shard::WHOLE).unwrap();
        assert!(check(&dir, &spec, Kind::Runs, Shard::WHOLE).is_err());
        drop(dry);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
