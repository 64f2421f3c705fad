//! Why a campaign did not run.

use crate::error::InputError;

/// Why a campaign did not run.
#[derive(Debug)]
pub enum CampaignError {
    /// Refused before any run (bad directory state): exit code 2.
    Refused(InputError),
    /// I/O failure (unwritable directory, disk full): exit code 1.
    Io(String),
}

impl std::fmt::Display for CampaignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CampaignError::Refused(e) => write!(f, "{e}"),
            CampaignError::Io(s) => write!(f, "{s}"),
        }
    }
}
