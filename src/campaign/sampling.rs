//! Samplers: the inputs of run `run_id` as a pure function of (campaign seed, runs, run_id).
//!
//! Every sampler first places the run in the unit cube, one coordinate per dispersed input, then
//! maps each coordinate through its distribution's inverse CDF. No sampler holds a design in
//! memory, so any shard or a resumed process computes any run's inputs alone:
//! - `random`: the coordinate of input `path` is one draw of a Xoshiro256++ stream seeded from
//!   (run seed, key of `path`), so it depends on (campaign seed, run_id, path) alone: common
//!   random numbers, whatever the other dispersed inputs are.
//! - `lhs`: the stratum of run `run_id` for input `path` is a pseudo-random permutation of
//!   0..runs keyed by (campaign seed, `path`), evaluated at run_id (Kensler's hashed permutation
//!   with cycle walking: a bijection computed in O(1) without storing it); the position inside
//!   the stratum is the `random` draw of (run, path). The value depends on (campaign seed, runs,
//!   run_id, path) alone.
//! - `sobol`: point `run_id` of the Sobol sequence (Joe-Kuo direction numbers, 32 bits), either
//!   plain (cell centre at 2^-33) or Owen-scrambled by a seeded hash per dimension (Burley 2020,
//!   Laine-Karras hash) with the digits below 2^-32 filled from the run's stream. The dimension
//!   of an input is its rank in path order, so its value depends on the inputs whose paths sort
//!   before it (the first dimensions are the best-distributed ones; a path-keyed dimension
//!   would waste them).
//! - `grid`: the full factorial of the axes, first dispersed path varying slowest.
//! - `saltelli`: the A, B and AB_i matrices of a Sobol'-index design (`crate::campaign::saltelli`).

use rand::RngCore;

use crate::campaign::dist::Distribution;
use crate::campaign::saltelli::Design;
use crate::campaign::unit_cube::{open_unit, owen_scramble, permute, sobol_u32, TWO_POW_M32};
use crate::rng;
use crate::sensitivity::sobol::Layout;

/// The sampler of a campaign (`sampler = "..."`).
#[derive(serde::Deserialize, serde::Serialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    Random,
    Lhs,
    Sobol,
    Grid,
    Saltelli,
    /// Subset simulation (`[subset]`, see `crate::rare`): chains in standard normal space.
    Subset,
    /// Importance sampling (`[importance]`): a shifted, scaled normal proposal.
    Importance,
}

impl SamplerKind {
    pub fn as_str(self) -> &'static str {
        match self {
            SamplerKind::Random => "random",
            SamplerKind::Lhs => "lhs",
            SamplerKind::Sobol => "sobol",
            SamplerKind::Grid => "grid",
            SamplerKind::Saltelli => "saltelli",
            SamplerKind::Subset => "subset",
            SamplerKind::Importance => "importance",
        }
    }
}

/// Sub-stream keys for the design-level randomness (campaign seed, dimension), distinct from the
/// per-run streams of `crate::rng::stream`.
const LHS_KEY_STREAM: u64 = 0x4C48_5300_0000_0000;
const SOBOL_KEY_STREAM: u64 = 0x534F_424C_0000_0000;

/// The 64-bit key of a dispersed input's path: the first 8 bytes of its SHA-256, so it is the
/// same on every platform and in every release, and unrelated for different paths.
pub fn path_key(path: &str) -> u64 {
    use sha2::{Digest, Sha256};
    let h = Sha256::digest(path.as_bytes());
    u64::from_le_bytes(h[..8].try_into().expect("a SHA-256 has 32 bytes"))
}

/// Samples the inputs of any run of one campaign.
#[derive(Clone, Debug)]
pub struct Sampler {
    kind: SamplerKind,
    runs: u64,
    seed: u64,
    scramble: bool,
    dists: Vec<Distribution>,
    /// [`path_key`] of each dimension's path.
    path_keys: Vec<u64>,
    lhs_keys: Vec<u32>,
    sobol_seeds: Vec<u32>,
    grid_lens: Vec<u64>,
    grid_strides: Vec<u64>,
    saltelli: Option<Design>,
    /// Importance sampling's proposal in standard normal space.
    proposal: Option<crate::rare::importance::Proposal>,
}

impl Sampler {
    /// `dims`: (dotted path, distribution) in dimension order. The caller has validated the
    /// combination (see `spec`).
    pub fn new(
        kind: SamplerKind,
        runs: u64,
        seed: u64,
        scramble: bool,
        dims: Vec<(String, Distribution)>,
    ) -> Sampler {
        let n = dims.len();
        let path_keys: Vec<u64> = dims.iter().map(|(p, _)| path_key(p)).collect();
        let dists: Vec<Distribution> = dims.into_iter().map(|(_, d)| d).collect();
        let key = |base: u64, d: usize| rng::derive_seed(seed, base + d as u64) as u32;
        let lhs_key = |k: u64| rng::derive_seed(rng::derive_seed(seed, LHS_KEY_STREAM), k) as u32;
        // Axis lengths only: a value is computed when a run asks for it (an axis may be as
        // long as the campaign).
        let grid_lens: Vec<u64> = if kind == SamplerKind::Grid {
            dists.iter().map(|d| d.grid_len()).collect()
        } else {
            Vec::new()
        };
        let mut grid_strides = vec![1u64; grid_lens.len()];
        for d in (0..grid_lens.len().saturating_sub(1)).rev() {
            grid_strides[d] = grid_strides[d + 1].saturating_mul(grid_lens[d + 1]);
        }
        Sampler {
            kind,
            runs,
            seed,
            scramble,
            lhs_keys: path_keys.iter().map(|k| lhs_key(*k)).collect(),
            path_keys,
            sobol_seeds: (0..n).map(|d| key(SOBOL_KEY_STREAM, d)).collect(),
            dists,
            grid_lens,
            grid_strides,
            saltelli: None,
            proposal: None,
        }
    }

    /// Importance sampling: draw each run's standard normal point from `proposal`.
    pub fn with_proposal(mut self, proposal: crate::rare::importance::Proposal) -> Sampler {
        self.proposal = Some(proposal);
        self
    }

    /// The run's point in standard normal space (subset: its level-0 draw; importance: its
    /// proposal's draw), from the run's sampler stream.
    pub fn normal_point(&self, run_id: u64, out: &mut Vec<f64>) {
        let mut stream = rng::xoshiro(rng::derive_seed(
            self.run_seed(run_id),
            rng::stream::SAMPLER,
        ));
        match &self.proposal {
            Some(p) => p.draw(&mut stream, out),
            None => {
                out.clear();
                for _ in &self.dists {
                    out.push(crate::rare::normal_space::standard_normal(&mut stream));
                }
            }
        }
    }

    /// A `saltelli` sampler of `runs / layout.stride()` base points.
    pub fn with_saltelli(mut self, second_order: bool) -> Sampler {
        let layout = Layout {
            d: self.dists.len(),
            second_order,
        };
        let base_points = self.runs / layout.stride() as u64;
        self.saltelli = Some(Design::new(layout, base_points, self.seed));
        self
    }

    /// The Saltelli design (sampler = "saltelli").
    pub fn saltelli(&self) -> Option<&Design> {
        self.saltelli.as_ref()
    }

    pub fn kind(&self) -> SamplerKind {
        self.kind
    }

    /// The run seed (both phases and the sampler stream derive from it). In a Saltelli design
    /// every run of a base point has the seed of its A run, so the random wind's realisation is
    /// the same in A, B and every AB_i: their outputs differ by the inputs alone.
    pub fn run_seed(&self, run_id: u64) -> u64 {
        match &self.saltelli {
            Some(d) => {
                let s = d.layout.stride() as u64;
                rng::run_seed(self.seed, run_id - run_id % s)
            }
            None => rng::run_seed(self.seed, run_id),
        }
    }

    /// The run's point in the unit cube (open interval per coordinate); not for `grid`.
    pub fn unit_point(&self, run_id: u64, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.dists.len());
        if let Some(design) = &self.saltelli {
            design.unit_point(run_id, out);
            return;
        }
        let sampler_seed = rng::derive_seed(self.run_seed(run_id), rng::stream::SAMPLER);
        match self.kind {
            SamplerKind::Random
            | SamplerKind::Grid
            | SamplerKind::Lhs
            | SamplerKind::Saltelli
            | SamplerKind::Subset
            | SamplerKind::Importance => {
                for (d, u) in out.iter_mut().enumerate() {
                    let r = self.path_draw(sampler_seed, d);
                    *u = if self.kind == SamplerKind::Lhs {
                        let stratum = permute(run_id as u32, self.runs as u32, self.lhs_keys[d]);
                        ((stratum as f64 + r) / self.runs as f64).min(1.0 - f64::EPSILON / 2.0)
                    } else {
                        r
                    };
                }
            }
            SamplerKind::Sobol => {
                let mut stream = rng::xoshiro(sampler_seed);
                for (d, u) in out.iter_mut().enumerate() {
                    // One draw per dimension, plain or scrambled, so the streams stay aligned.
                    let r = open_unit(stream.next_u64());
                    let x = sobol_u32(run_id as u32, d);
                    *u = if self.scramble {
                        let x = owen_scramble(x, self.sobol_seeds[d]);
                        (x as f64 + r) * TWO_POW_M32
                    } else {
                        (x as f64 + 0.5) * TWO_POW_M32
                    };
                }
            }
        }
    }

    /// The uniform draw of dimension `d` in the run whose sampler seed is `sampler_seed`: the
    /// first output of a stream keyed by the dimension's path, never by its position.
    fn path_draw(&self, sampler_seed: u64, d: usize) -> f64 {
        let mut stream = rng::xoshiro(rng::derive_seed(sampler_seed, self.path_keys[d]));
        open_unit(stream.next_u64())
    }

    /// The inputs of `run_id`, in dimension order, into `out` (cleared first).
    pub fn inputs(&self, run_id: u64, out: &mut Vec<f64>) {
        out.clear();
        if self.kind == SamplerKind::Grid {
            for (d, dist) in self.dists.iter().enumerate() {
                let i = (run_id / self.grid_strides[d]) % self.grid_lens[d];
                out.push(dist.grid_value(i));
            }
            return;
        }
        if matches!(self.kind, SamplerKind::Subset | SamplerKind::Importance) {
            let mut u = Vec::with_capacity(self.dists.len());
            self.normal_point(run_id, &mut u);
            crate::rare::normal_space::map_point(&self.dists, &u, out);
            return;
        }
        out.resize(self.dists.len(), 0.0);
        self.unit_point(run_id, out);
        for (x, d) in out.iter_mut().zip(&self.dists) {
            *x = d.quantile(*x);
        }
    }

    /// Number of points of a grid (product of the axis lengths).
    pub fn grid_size(dists: &[Distribution]) -> Option<u64> {
        dists
            .iter()
            .try_fold(1u64, |acc, d| acc.checked_mul(d.grid_len()))
    }
}
