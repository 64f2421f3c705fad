//! Faults and delays that tests inject into a campaign, compiled only into test builds: the
//! crate's own unit tests, and builds with the `test-support` feature, which `cargo test` turns
//! on for the integration tests and the `airdrop` binary they run (the crate's dev-dependency on
//! itself). A release build (`cargo build --release`, `cargo install`) has no hook at all: the
//! runners' calls (`Options::after_run`, `Options::injected_write_fault`) compile to nothing.
//!
//! - a delay after each run, so a test can kill a campaign mid-way whatever the physics costs
//!   (in the binary: the environment variable [`RUN_DELAY_ENV`], whole milliseconds);
//! - a failed write of the n-th part, as a full disk gives.

/// What a test asks of a campaign (`Options::test_hooks`); the default asks nothing.
#[cfg(any(test, feature = "test-support"))]
#[derive(Clone, Debug, Default)]
pub struct TestHooks {
    /// Sleep this long after each run.
    pub run_delay: std::time::Duration,
    /// Fail, as a full disk would, when writing part number `n` (0-based, counted per call of
    /// the runner's writer).
    pub fail_writing_part: Option<u64>,
}

/// The environment variable a test build of `airdrop run` reads [`TestHooks::run_delay`] from.
#[cfg(any(test, feature = "test-support"))]
pub const RUN_DELAY_ENV: &str = "AIRDROP_TEST_RUN_DELAY_MS";

#[cfg(any(test, feature = "test-support"))]
impl TestHooks {
    /// The hooks a test sets in the environment of the binary (unset: none).
    pub fn from_env() -> Result<TestHooks, crate::error::InputError> {
        let run_delay = match std::env::var(RUN_DELAY_ENV) {
            Ok(v) => std::time::Duration::from_millis(v.parse().map_err(|_| {
                crate::error::InputError::new(RUN_DELAY_ENV, &v, "must be whole milliseconds")
            })?),
            Err(_) => std::time::Duration::ZERO,
        };
        Ok(TestHooks {
            run_delay,
            fail_writing_part: None,
        })
    }
}
