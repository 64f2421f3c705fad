//! A trace file (`simulate --trace`) read back into phase-1 rows and phase-2 frames.

use crate::file_metadata as keys;
use crate::output::trace::col;
use std::path::Path;

use super::data::Table;
use crate::error::Error;
use crate::error::InputError;
use crate::scenario::Scenario;

/// One traced instant of phase 1 (bay frame).
#[derive(Clone, Debug, PartialEq)]
pub struct P1Row {
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub theta_deg: f64,
    pub pitch_rate_dps: f64,
    pub pitch_accel_dps2: f64,
    pub status: String,
    /// Danger points in the order of `TraceData::danger_names` (`None` where null).
    pub danger_m: Vec<Option<[f64; 2]>>,
}

/// One node of one phase-2 frame (ground frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct P2Node {
    pub node: i64,
    pub x_m: f64,
    pub y_m: f64,
    pub tension_n: f64,
    pub overload_x_g: f64,
    pub overload_y_g: f64,
}

/// All nodes at one traced phase-2 instant, ordered by node index (0 = payload, the last the
/// pilot, the one before it the bag).
#[derive(Clone, Debug, PartialEq)]
pub struct P2Frame {
    pub t_s: f64,
    pub nodes: Vec<P2Node>,
}

impl P2Frame {
    /// Index (into `nodes`) of the bag, if the frame has payload, bag and pilot.
    pub fn bag_index(&self) -> Option<usize> {
        (self.nodes.len() >= 3).then(|| self.nodes.len() - 2)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct TraceData {
    pub phase1: Vec<P1Row>,
    pub danger_names: Vec<String>,
    pub phase2: Vec<P2Frame>,
    /// The scenario of the run, from the file metadata `airdrop.scenario` (when present).
    pub scenario: Option<Scenario>,
    /// The run's summary (`simulate --json` keys), from the file metadata `airdrop.summary`
    /// (when present).
    pub summary: Option<serde_json::Map<String, serde_json::Value>>,
}

impl TraceData {
    /// A number of the run's summary, when the trace carries it.
    pub fn summary_f64(&self, key: &str) -> Option<f64> {
        self.summary.as_ref()?.get(key)?.as_f64()
    }
}

impl TraceData {
    pub fn read(path: &Path) -> Result<TraceData, Error> {
        let table = Table::read(path)?;
        TraceData::from_table(&table, &path.display().to_string())
    }

    pub fn from_table(table: &Table, origin: &str) -> Result<TraceData, Error> {
        let need = |name: &str| {
            table.f64(name).ok_or_else(|| {
                Error::Input(InputError::new(
                    origin,
                    "",
                    format!("is not a trace file (no numeric column `{name}`)"),
                ))
            })
        };
        let t = need(col::T_S)?;
        let phase = need(col::PHASE)?;
        let x = need(col::X_M)?;
        let y = need(col::Y_M)?;
        let n = table.rows;
        let opt = |name: &str| table.f64(name).unwrap_or_else(|| vec![None; n]);
        let node = opt(col::NODE);
        let theta = opt(col::THETA_DEG);
        let rate = opt(col::PITCH_RATE_DPS);
        let accel = opt(col::PITCH_ACCEL_DPS2);
        let tension = opt(col::TENSION_N);
        let ox = opt(col::OVERLOAD_X_G);
        let oy = opt(col::OVERLOAD_Y_G);
        let status = table.str(col::STATUS).unwrap_or_else(|| vec![None; n]);
        let danger_names: Vec<String> = table
            .columns
            .iter()
            .filter_map(|c| {
                c.name
                    .strip_prefix("danger_")
                    .and_then(|s| s.strip_suffix("_x_m"))
                    .map(str::to_string)
            })
            .filter(|name| table.column(&format!("danger_{name}_y_m")).is_some())
            .collect();
        type XyColumns = (Vec<Option<f64>>, Vec<Option<f64>>);
        let danger: Vec<XyColumns> = danger_names
            .iter()
            .map(|name| {
                (
                    opt(&format!("danger_{name}_x_m")),
                    opt(&format!("danger_{name}_y_m")),
                )
            })
            .collect();
        let scenario = match table.metadata.get(keys::SCENARIO) {
            Some(text) => Some(
                Scenario::from_toml_str(text, &format!("{origin} (metadata airdrop.scenario)"))
                    .map_err(Error::Input)?,
            ),
            None => None,
        };

        let mut phase1 = Vec::new();
        let mut p2_rows: Vec<(f64, P2Node)> = Vec::new();
        for i in 0..n {
            let (Some(t), Some(ph), Some(x), Some(y)) = (t[i], phase[i], x[i], y[i]) else {
                continue;
            };
            if ph == 1.0 {
                phase1.push(P1Row {
                    t_s: t,
                    x_m: x,
                    y_m: y,
                    theta_deg: theta[i].unwrap_or(f64::NAN),
                    pitch_rate_dps: rate[i].unwrap_or(f64::NAN),
                    pitch_accel_dps2: accel[i].unwrap_or(f64::NAN),
                    status: status[i].clone().unwrap_or_default(),
                    danger_m: danger
                        .iter()
                        .map(|(dx, dy)| match (dx[i], dy[i]) {
                            (Some(a), Some(b)) => Some([a, b]),
                            _ => None,
                        })
                        .collect(),
                });
            } else if ph == 2.0 {
                p2_rows.push((
                    t,
                    P2Node {
                        node: node[i].map_or(-1, |v| v as i64),
                        x_m: x,
                        y_m: y,
                        tension_n: tension[i].unwrap_or(f64::NAN),
                        overload_x_g: ox[i].unwrap_or(f64::NAN),
                        overload_y_g: oy[i].unwrap_or(f64::NAN),
                    },
                ));
            }
        }
        phase1.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        // Group phase-2 rows by instant: the writer emits each instant's nodes together, but
        // sorting (stable) makes the reader independent of that.
        p2_rows.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.node.cmp(&b.1.node)));
        let mut phase2: Vec<P2Frame> = Vec::new();
        for (t, nd) in p2_rows {
            match phase2.last_mut() {
                Some(f) if f.t_s == t => {
                    // Two rows for one node at one instant (an event traced twice): keep the
                    // later, so a frame holds each node once.
                    if f.nodes.last().map(|l| l.node) == Some(nd.node) {
                        *f.nodes.last_mut().expect("non-empty") = nd;
                    } else {
                        f.nodes.push(nd);
                    }
                }
                _ => phase2.push(P2Frame {
                    t_s: t,
                    nodes: vec![nd],
                }),
            }
        }
        Ok(TraceData {
            phase1,
            danger_names,
            phase2,
            scenario,
            summary: table
                .metadata
                .get(keys::SUMMARY)
                .and_then(|t| serde_json::from_str(t).ok()),
        })
    }

    /// Time series of one phase-2 node (by node index): (t, node).
    pub fn node_series(&self, node: i64) -> Vec<(f64, P2Node)> {
        self.phase2
            .iter()
            .filter_map(|f| f.nodes.iter().find(|n| n.node == node).map(|n| (f.t_s, *n)))
            .collect()
    }

    /// Status changes of phase 1: (time the status began, its name), the first status included.
    pub fn status_changes(&self) -> Vec<(f64, String)> {
        let mut out: Vec<(f64, String)> = Vec::new();
        for r in &self.phase1 {
            if out.last().map(|(_, s)| s != &r.status).unwrap_or(true) {
                out.push((r.t_s, r.status.clone()));
            }
        }
        out
    }
}
