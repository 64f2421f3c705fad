//! `airdrop merge DIR --out FILE.parquet`: every part of a campaign directory (any set of parts,
//! also gathered from several machines) into one file sorted by run_id, metadata kept.

use std::path::{Path, PathBuf};

use clap::Args;

use super::status::{collect_error, collect_error_refusing_damage};
use crate::campaign::collect::{completeness, find_parts, merge as merge_parts};
use crate::error::Error;
use crate::error::InputError;

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Campaign output directory.
    pub dir: PathBuf,
    /// The merged Parquet file to write (atomically).
    #[arg(long, value_name = "FILE.parquet")]
    pub out: PathBuf,
}

/// Refuse an output inside the campaign directory: readers take `DIR/*.parquet`, so a merged
/// file there counts every run twice, and a name like a part's would replace that part.
fn refuse_out_inside(dir: &Path, out: &Path) -> Result<(), Error> {
    if !dir.is_dir() {
        return Ok(());
    }
    let Ok(dir_c) = dir.canonicalize() else {
        return Ok(());
    };
    // The output may not exist yet: resolve its parent (the current directory if none).
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let Ok(parent_c) = parent.canonicalize() else {
        return Ok(()); // the write itself reports a missing parent
    };
    if parent_c.starts_with(&dir_c) {
        return Err(Error::Input(InputError::new(
            "--out",
            out.display(),
            format!(
                "lies inside the campaign directory {}: write the merged file outside it \
                 (readers take DIR/*.parquet, which would then count every run twice)",
                dir.display()
            ),
        )));
    }
    Ok(())
}

pub fn merge(a: &MergeArgs) -> Result<(), Error> {
    refuse_out_inside(&a.dir, &a.out)?;
    let parts = find_parts(&a.dir).map_err(collect_error)?;
    let (c, _) = completeness(&parts).map_err(collect_error_refusing_damage)?;
    let n = merge_parts(&parts, &a.out).map_err(collect_error_refusing_damage)?;
    println!(
        "merged {} part file(s) of campaign {} into {} ({} rows sorted by run_id)",
        parts.files.len(),
        parts.campaign_name,
        a.out.display(),
        n
    );
    if !c.duplicate_run_ids.is_empty() {
        // merge refused any copies that differ: these are identical, and one of each is kept.
        eprintln!(
            "note: {} run_id(s) were in more than one part, as identical copies; the merged file \
             holds one of each",
            c.duplicate_run_ids.len()
        );
    }
    if c.missing_count > 0 || !c.unexpected_run_ids.is_empty() {
        eprintln!(
            "warning: the campaign is incomplete ({} of {} run_ids missing, {} outside 0..{}); \
             see `airdrop status`",
            c.missing_count,
            c.runs,
            c.unexpected_run_ids.len(),
            c.runs
        );
    }
    Ok(())
}
