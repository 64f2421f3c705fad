//! The columns a rare-event campaign adds to its rows. Subset simulation: `level`, `chain`,
//! `step` (where the run sits in the level loop), `accepted` (the chain moved to this run's
//! point), `limit_g` and `in_failure_domain` (the run's own point), and `std_normal_<input>`
//! (the point in standard normal space). Importance sampling: `limit_g`, `in_failure_domain`,
//! `importance_weight` and `std_normal_<input>`. Role `sampler` for the sampler's bookkeeping,
//! `output` for `limit_g` and `in_failure_domain`.

use crate::campaign::dim::Dim;
use crate::campaign::sampling::Sampler;
use crate::campaign::spec::CampaignSpec;
use crate::output::table::{Column, ColumnData};
use crate::summary::Summary;

/// Prefix of the standard normal coordinates' columns.
pub const STD_NORMAL_PREFIX: &str = "std_normal_";

/// Which method wrote the row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    Subset,
    Importance,
}

/// A rare-event run's own cells.
#[derive(Clone, Debug, PartialEq)]
pub struct RareCells {
    pub method: Method,
    pub level: u32,
    /// `None` at level 0 (independent draws).
    pub chain: Option<u64>,
    /// 1-based step of the chain; `None` at level 0.
    pub step: Option<u64>,
    /// Subset: the run's point lies in its level's domain (`g <= threshold`), so the chain moved
    /// to it (a failed run is a rejected proposal: false). Level 0: true (every draw is a state).
    pub accepted: bool,
    /// `None`: the run failed (no limit-state value).
    pub limit_g: Option<f64>,
    pub importance_weight: f64,
    pub u: Vec<f64>,
}

impl RareCells {
    pub fn in_failure_domain(&self) -> Option<bool> {
        self.limit_g.map(|g| g < 0.0)
    }
}

/// Importance sampling's cells of one run (None for other campaigns).
pub fn importance_cells(
    spec: &CampaignSpec,
    sampler: &Sampler,
    run_id: u64,
    summary: &Summary,
) -> Option<RareCells> {
    let Some(crate::rare::spec::RareSpec::Importance { limit, proposal }) = &spec.rare else {
        return None;
    };
    let mut u = Vec::with_capacity(spec.dims.len());
    sampler.normal_point(run_id, &mut u);
    Some(RareCells {
        method: Method::Importance,
        level: 0,
        chain: None,
        step: None,
        accepted: true,
        limit_g: limit.g(summary),
        importance_weight: proposal.log_weight(&u).exp(),
        u,
    })
}

/// Append the rare-event columns when the rows carry them (every row of a part does, or none).
pub fn append<'a>(
    dims: &[Dim],
    rows: impl IntoIterator<Item = Option<&'a RareCells>>,
    cols: &mut Vec<Column>,
) {
    let mut rows = rows.into_iter().peekable();
    let Some(Some(first)) = rows.peek() else {
        return;
    };
    let method = first.method;
    let cells: Vec<&RareCells> = rows
        .map(|r| r.expect("every row of a rare-event part has its cells"))
        .collect();
    push_columns(dims, method, &cells, cols);
}

/// The rare-event columns of a zero-row file of `method`'s campaign (the manifest, whose
/// schema is the parts' so that dataset readers take the directory as one table).
pub fn append_empty(dims: &[Dim], method: Method, cols: &mut Vec<Column>) {
    push_columns(dims, method, &[], cols);
}

fn push_columns(dims: &[Dim], method: Method, cells: &[&RareCells], cols: &mut Vec<Column>) {
    let mut push = |name: &str, unit: &str, role: &'static str, data: ColumnData| {
        let mut c = Column::new(name, unit, data);
        c.role = Some(role);
        cols.push(c);
    };
    if method == Method::Subset {
        push(
            "level",
            "",
            "sampler",
            ColumnData::I64(cells.iter().map(|c| Some(c.level as i64)).collect()),
        );
        push(
            "chain",
            "",
            "sampler",
            ColumnData::I64(cells.iter().map(|c| c.chain.map(|x| x as i64)).collect()),
        );
        push(
            "step",
            "",
            "sampler",
            ColumnData::I64(cells.iter().map(|c| c.step.map(|x| x as i64)).collect()),
        );
        push(
            "accepted",
            "-",
            "sampler",
            ColumnData::Bool(cells.iter().map(|c| Some(c.accepted)).collect()),
        );
    }
    push(
        "limit_g",
        "",
        "output",
        ColumnData::F64(cells.iter().map(|c| c.limit_g).collect()),
    );
    push(
        "in_failure_domain",
        "-",
        "output",
        ColumnData::Bool(cells.iter().map(|c| c.in_failure_domain()).collect()),
    );
    if method == Method::Importance {
        push(
            "importance_weight",
            "",
            "sampler",
            ColumnData::F64(cells.iter().map(|c| Some(c.importance_weight)).collect()),
        );
    }
    for (d, dim) in dims.iter().enumerate() {
        push(
            &format!("{STD_NORMAL_PREFIX}{}", dim.column),
            "",
            "sampler",
            ColumnData::F64(cells.iter().map(|c| Some(c.u[d])).collect()),
        );
    }
}
