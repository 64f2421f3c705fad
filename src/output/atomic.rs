//! Files that appear whole or not at all, and nothing else meanwhile.
//!
//! Dataset readers that open a whole directory (polars reads every non-empty file below it,
//! hidden or not, and refuses mixed extensions) must never meet a file being written, nor one a
//! killed writer left. So on Linux a file is written unnamed, `open(dir, O_TMPFILE)`, then fsynced
//! and linked into place by its `/proc/self/fd` path (`linkat`, AT_SYMLINK_FOLLOW): until the link
//! the directory shows nothing, and a killed writer leaves nothing (the kernel frees the inode).
//! Where the filesystem has no O_TMPFILE (NFS, non-Linux systems) the file is written under a
//! hidden temporary name outside its directory, in the parent (`G/.D.NAME.tmp-<pid>` for
//! `G/D/NAME`), fsynced and renamed into D, so D still never shows it; a killed writer leaves it
//! in G, where `run --resume` removes it ([`staged_outside`]). Only when the parent is on another
//! filesystem or not writable is the temporary in D itself (`D/.NAME.tmp-<pid>`). Either way a
//! file under its final name is always complete.

use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};

/// How a file is staged before it takes its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Staging {
    /// Unnamed (O_TMPFILE) where the filesystem has it, else [`Staging::HiddenName`].
    Best,
    /// A hidden temporary name (outside the file's directory where it can be), renamed into place.
    HiddenName,
}

/// Write the file at `path` with `write` (given the open file, returning it once written),
/// atomically: fsynced, then given its name; on error nothing is left.
pub fn write_file(path: &Path, write: impl FnOnce(File) -> io::Result<File>) -> io::Result<()> {
    write_file_staged(path, Staging::Best, write)
}

/// [`write_file`] with the staging chosen (tests force the hidden-name fallback).
pub fn write_file_staged(
    path: &Path,
    staging: Staging,
    write: impl FnOnce(File) -> io::Result<File>,
) -> io::Result<()> {
    #[cfg(target_os = "linux")]
    if staging == Staging::Best {
        if let Some(file) = unnamed::create(parent_dir(path)) {
            let file = write(file)?;
            file.sync_all()?;
            return unnamed::link(&file, path);
        }
    }
    let _ = staging;
    let staged = outside_tmp_path(path).and_then(|t| Some((File::create(&t).ok()?, t)));
    let (file, tmp) = match staged {
        Some(staged) => staged,
        None => {
            let t = tmp_path(path);
            (File::create(&t)?, t)
        }
    };
    let result = (|| {
        let file = write(file)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The directory `path` is in (`.` for a bare file name).
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// The hidden temporary name beside `path` (`.NAME.tmp-<pid>`), where the filesystem has no
/// unnamed files and the parent directory cannot stage it.
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(".tmp-{}", std::process::id()));
    path.with_file_name(name)
}

/// The staging place of `D/NAME` outside D: the parent directory G and the prefix `.D.` of
/// the names staged there. None when D has no name (`.`, `..`) or G is on another filesystem
/// (a rename from G into D would fail).
fn outside(dir: &Path) -> Option<(PathBuf, String)> {
    use std::os::unix::fs::MetadataExt;
    let name = dir.file_name()?.to_str()?;
    let grand = match dir.parent() {
        Some(g) if !g.as_os_str().is_empty() => g,
        _ => Path::new("."),
    };
    let same_fs = std::fs::metadata(dir).ok()?.dev() == std::fs::metadata(grand).ok()?.dev();
    same_fs.then(|| (grand.to_path_buf(), format!(".{name}.")))
}

/// `G/.D.NAME.tmp-<pid>` for `path` = `G/D/NAME` (see [`outside`]).
fn outside_tmp_path(path: &Path) -> Option<PathBuf> {
    let (grand, prefix) = outside(parent_dir(path))?;
    let name = path.file_name()?.to_str()?;
    Some(grand.join(format!("{prefix}{name}.tmp-{}", std::process::id())))
}

/// The temporary files a killed writer left beside `dir` while staging files of it (the
/// fallback without unnamed files: `G/.D.NAME.tmp-<pid>`), each with the name it was to take
/// in `dir`. (Those in `dir` itself, `.NAME.tmp-<pid>`, are in the campaign listing.) The
/// caller removes those of its own files (`run --resume`, which holds the shard's lock).
pub fn staged_outside(dir: &Path) -> Vec<(PathBuf, String)> {
    let Some((grand, prefix)) = outside(dir) else {
        return Vec::new();
    };
    let Ok(rd) = std::fs::read_dir(&grand) else {
        return Vec::new();
    };
    let mut out: Vec<(PathBuf, String)> = rd
        .filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().to_str()?.to_string();
            let (target, _pid) = name.strip_prefix(&prefix)?.split_once(".tmp-")?;
            Some((e.path(), target.to_string()))
        })
        .collect();
    out.sort();
    out
}

#[cfg(target_os = "linux")]
mod unnamed {
    use std::fs::File;
    use std::io;
    use std::os::fd::AsRawFd;
    use std::path::Path;

    use rustix::fs::{AtFlags, Mode, OFlags, CWD};

    /// An unnamed regular file in `dir`, or None when the filesystem cannot make one (the caller
    /// falls back to a named temporary file, which reports any real error such as EACCES).
    pub fn create(dir: &Path) -> Option<File> {
        rustix::fs::openat(
            CWD,
            dir,
            OFlags::TMPFILE | OFlags::WRONLY | OFlags::CLOEXEC,
            Mode::from_raw_mode(0o644),
        )
        .ok()
        .map(File::from)
    }

    /// Give the unnamed `file` the name `path`. linkat refuses an existing name, so a file that
    /// replaces another (a manifest rewritten) is linked to a hidden name first and renamed over
    /// it: complete by then, and named like the target (`.NAME.tmp-<pid>.parquet`), so even a
    /// crash between the two steps leaves a whole file that readers of the directory accept.
    pub fn link(file: &File, path: &Path) -> io::Result<()> {
        let proc_path = format!("/proc/self/fd/{}", file.as_raw_fd());
        let link_to = |to: &Path| {
            rustix::fs::linkat(CWD, proc_path.as_str(), CWD, to, AtFlags::SYMLINK_FOLLOW)
                .map_err(io::Error::from)
        };
        match link_to(path) {
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                let mut tmp = super::tmp_path(path).into_os_string();
                if let Some(ext) = path.extension() {
                    tmp.push(".");
                    tmp.push(ext);
                }
                let tmp = std::path::PathBuf::from(tmp);
                let _ = std::fs::remove_file(&tmp);
                link_to(&tmp)?;
                std::fs::rename(&tmp, path).inspect_err(|_| {
                    let _ = std::fs::remove_file(&tmp);
                })
            }
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    fn fresh(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("airdrop-atomic-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn write_bytes(bytes: &'static [u8]) -> impl FnOnce(File) -> io::Result<File> {
        move |mut f| {
            io::Write::write_all(&mut f, bytes)?;
            Ok(f)
        }
    }

    /// While an unnamed file is written the directory shows nothing: a process killed at that
    /// moment leaves nothing for a directory reader to trip on.
    #[cfg(target_os = "linux")]
    #[test]
    fn an_unnamed_file_is_invisible_until_complete() {
        let dir = fresh("unnamed");
        let path = dir.join("a.parquet");
        write_file(&path, |mut f| {
            io::Write::write_all(&mut f, b"half")?;
            assert_eq!(names(&dir), Vec::<String>::new());
            assert_eq!(
                staged_outside(&dir),
                [],
                "no temporary anywhere: the file is unnamed"
            );
            io::Write::write_all(&mut f, b" and half")?;
            Ok(f)
        })
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"half and half");
        assert_eq!(names(&dir), ["a.parquet"]);
        // Replacing an existing file leaves only the new content under the name.
        write_file(&path, write_bytes(b"second")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert_eq!(names(&dir), ["a.parquet"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The fallback for filesystems without O_TMPFILE: a hidden name outside the directory
    /// while writing (the directory shows nothing), renamed over the target after; a killed
    /// writer's temporary is found by [`staged_outside`] with the name it was to take.
    #[test]
    fn the_hidden_name_fallback_stages_outside_the_directory() {
        let base = fresh("hidden");
        let dir = base.join("d");
        std::fs::create_dir(&dir).unwrap();
        let path = dir.join("a.parquet");
        let staged = format!(".d.a.parquet.tmp-{}", std::process::id());
        write_file_staged(&path, Staging::HiddenName, |mut f| {
            io::Write::write_all(&mut f, b"x")?;
            assert_eq!(names(&dir), Vec::<String>::new());
            assert_eq!(names(&base), [staged.clone(), "d".into()]);
            assert_eq!(
                staged_outside(&dir),
                [(base.join(&staged), "a.parquet".into())]
            );
            Ok(f)
        })
        .unwrap();
        write_file_staged(&path, Staging::HiddenName, write_bytes(b"y")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"y");
        assert_eq!(names(&dir), ["a.parquet"]);
        assert_eq!(names(&base), ["d"]);
        assert_eq!(staged_outside(&dir), []);
        std::fs::remove_dir_all(&base).unwrap();
    }

    /// A failed write leaves neither the file nor a temporary, whichever the staging.
    #[test]
    fn a_failed_write_leaves_nothing() {
        for staging in [Staging::Best, Staging::HiddenName] {
            let dir = fresh(&format!("failed-{staging:?}"));
            let err = write_file_staged(&dir.join("a.parquet"), staging, |mut f| {
                io::Write::write_all(&mut f, b"partial")?;
                Err(io::Error::other("disk full"))
            })
            .unwrap_err();
            assert_eq!(err.to_string(), "disk full");
            assert_eq!(names(&dir), Vec::<String>::new(), "{staging:?}");
            assert_eq!(staged_outside(&dir), [], "{staging:?}");
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }

    /// A bare file name is written in the current directory.
    #[test]
    fn a_bare_name_lives_in_the_current_directory() {
        assert_eq!(parent_dir(Path::new("a.parquet")), Path::new("."));
        assert_eq!(parent_dir(Path::new("d/a.parquet")), Path::new("d"));
    }
}
