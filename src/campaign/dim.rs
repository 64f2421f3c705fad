//! One dispersed input of a campaign: its dotted scenario path, column, unit and distribution.

use crate::campaign::dist::Distribution;

/// One dispersed input.
#[derive(Clone, Debug, PartialEq)]
pub struct Dim {
    /// Dotted scenario path, e.g. `extraction.traction_ratio`.
    pub path: String,
    /// Parquet column: the path with `.` replaced by `_`.
    pub column: String,
    /// Unit from the key's suffix ("" dimensionless).
    pub unit: String,
    pub dist: Distribution,
}
