//! How to run a campaign: the output directory, threads, shard, resume, dry run, progress bar
//! and the cancel flag.

use std::io;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use crate::campaign::naming::Shard;
#[cfg(any(test, feature = "test-support"))]
use crate::campaign::test_hooks;

/// How to run.
#[derive(Clone, Debug)]
pub struct Options {
    pub out_dir: PathBuf,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    pub shard: Shard,
    pub resume: bool,
    pub dry_run: bool,
    /// Draw the progress bar on stderr.
    pub progress: bool,
    /// Set from another thread (the Python package's Ctrl-C) to stop starting runs: the runs
    /// in flight finish and are written, so the directory stays valid and `--resume` goes on.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Delays and faults a test injects (test builds only: see [`test_hooks`]).
    #[cfg(any(test, feature = "test-support"))]
    pub test_hooks: test_hooks::TestHooks,
}

impl Options {
    pub fn new(out_dir: impl Into<PathBuf>) -> Options {
        Options {
            out_dir: out_dir.into(),
            threads: None,
            shard: Shard::WHOLE,
            resume: false,
            dry_run: false,
            progress: false,
            cancel: None,
            #[cfg(any(test, feature = "test-support"))]
            test_hooks: test_hooks::TestHooks::default(),
        }
    }
}

impl Options {
    /// Called by the runners after each run: a test build's delay, nothing otherwise.
    #[inline]
    pub(crate) fn after_run(&self) {
        #[cfg(any(test, feature = "test-support"))]
        if !self.test_hooks.run_delay.is_zero() {
            std::thread::sleep(self.test_hooks.run_delay);
        }
    }

    /// Called by the runners before writing part number `part` (0-based): the error a test
    /// build injects, `None` otherwise.
    #[inline]
    pub(crate) fn injected_write_fault(&self, part: u64) -> Option<io::Error> {
        #[cfg(any(test, feature = "test-support"))]
        if self.test_hooks.fail_writing_part == Some(part) {
            return Some(io::Error::new(
                io::ErrorKind::StorageFull,
                "No space left on device (injected by the test hook)",
            ));
        }
        let _ = part;
        None
    }
}
