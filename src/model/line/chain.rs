//! The chain as a first-order system in structure-of-arrays form, its forces, and its RK4 step
//! (the shared [`crate::solver::Rk4`] over [`ChainRhs`], in the kernel chosen at run time).
//!
//! State layout: one vector `y = [x | y | vx | vy]`, each block `n_nodes` long, nodes numbered
//! 0 = payload, 1..=N line then canopy, N+1 = bag, N+2 = pilot. The derivative is
//! `[vx | vy | ax | ay]`. Stowed nodes (N >= i > n_dep) have a zero derivative: their mass
//! is in the bag and their state is set when they leave it. After line stretch the bag sits on
//! the apex (node N): both get the same acceleration from the sum of their forces over the sum
//! of their masses, so they move as one body.
//!
//! Nothing here allocates: every buffer is sized by [`ChainParams::resize`] when a run starts.

use crate::model::atmosphere::Air;
use crate::model::wind::WindField;
use crate::solver::{OdeSystem, Rk4};

use super::aero::{
    webster_normal, webster_tangential, CN_SUBCRITICAL, CN_SUPERCRITICAL, CT_HIGH, RN_CRITICAL,
    RN_POWER_LAW_MAX, RT_POWER_LAW_MAX,
};
use super::params::{DragCoefficients, LineModel, PayloadAero};

/// The wind is filled in groups of this many nodes (AVX2's doubles per register).
const WIND_GROUP: usize = 4;

/// Parameters of the chain in its current discrete state (what is deployed, air, masses).
#[derive(Clone, Debug, Default)]
pub struct ChainParams {
    /// Number of line-plus-canopy segments N.
    pub n_seg: usize,
    /// Segments 1..=n_line_seg are line (material 0), the rest canopy (material 1).
    pub n_line_seg: usize,
    pub n_nodes: usize,
    /// Number of deployed line/canopy nodes (0..=N); nodes 0..=n_dep are out of the bag.
    pub n_dep: usize,
    /// Line stretch has happened: the bag is on the apex.
    pub stretched: bool,
    /// Effective inverse masses per node (the apex and the bag share one after stretch).
    pub inv_mass: Vec<f64>,
    /// Per segment k = 1..=N.
    pub seg_l0: Vec<f64>,
    pub seg_inv_l0: Vec<f64>,
    pub seg_ea: Vec<f64>,
    pub seg_b: Vec<f64>,
    pub seg_mat: Vec<u8>,
    pub seg_pullout: Vec<f64>,
    pub bridle_l0: f64,
    pub bridle_ea: f64,
    pub bridle_b: f64,
    pub gravity: f64,
    /// Per material: diameter, drag model.
    pub mat_d: [f64; 2],
    pub mat_drag: [DragCoefficients; 2],
    /// Air-dependent factors, refreshed once per step by [`ChainParams::set_air`].
    pub mat_half_rho_d: [f64; 2],
    pub mat_d_over_nu: [f64; 2],
    pub payload_aero: Option<PayloadAero>,
    pub cos_alpha: f64,
    pub sin_alpha: f64,
    pub payload_drag_area: f64,
    pub payload_s_ref_cn: f64,
    pub payload_s_ref_ca: f64,
    pub bag_drag_area: f64,
    pub pilot_drag_area: f64,
    pub pilot_fill_time: f64,
    pub half_rho: f64,
    /// Wind field, read only when `windy` (when calm the relative air velocity is -v
    /// everywhere). Copied in with `clone_from`, which reuses its knot buffer.
    pub wind: WindField,
    pub windy: bool,
    /// Wind time offset: phase-2 t = 0 is `wind_t0` after the start of extraction.
    pub wind_t0: f64,
    /// Nodes held fixed (test hook for anchored configurations; empty in real runs).
    pub pins: Vec<usize>,
    /// The compiled copy of the stepping code that runs (kept across runs).
    kernel: SupportedKernel,
}

/// Per-evaluation scratch and diagnostics of the last derivative call.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    pub seg_len: Vec<f64>,
    /// Tension vector of segment k (towards node k), N/|l| times (r_k - r_k-1).
    pub seg_gx: Vec<f64>,
    pub seg_gy: Vec<f64>,
    /// Tension of segment k (index 0 unused).
    pub tension: Vec<f64>,
    pub wind_x: Vec<f64>,
    /// The random wind at the time whose bits are `random_wind_t_bits` (None: nothing cached):
    /// RK4's second and third stages share their time, and a step's last stage is the next
    /// step's first.
    pub random_wind_t_bits: Option<u64>,
    pub random_wind_x: f64,
    pub bridle_tension: f64,
    /// Pull-out resistance acting between the last deployed node and the bag (0 while closing).
    pub pullout_force: f64,
    /// Total force on the payload node (line plus aero, no gravity).
    pub payload_force: [f64; 2],
}

impl ChainParams {
    /// The kernel the stepping code runs.
    #[inline(always)]
    pub fn kernel(&self) -> Kernel {
        self.kernel.0
    }

    /// Run `k` from now on, if this CPU runs it (else nothing changes and false is returned).
    /// Both kernels give the same bits; the choice is there to compare them.
    pub fn set_kernel(&mut self, k: Kernel) -> bool {
        let ok = k.is_supported();
        if ok {
            self.kernel = SupportedKernel(k);
        }
        ok
    }

    /// Copy the model's per-segment data and size every buffer (reuses capacity across runs).
    pub fn resize(&mut self, m: &LineModel, scratch: &mut Scratch) {
        let n = m.segments();
        self.n_seg = n;
        self.n_line_seg = m.line_segments;
        self.n_nodes = n + 3;
        self.n_dep = 0;
        self.stretched = false;
        self.inv_mass.clear();
        self.inv_mass.resize(n + 3, 0.0);
        self.seg_l0.clone_from(&m.seg_l0_m);
        self.seg_inv_l0.clear();
        self.seg_inv_l0.extend(
            m.seg_l0_m
                .iter()
                .map(|&l| if l > 0.0 { 1.0 / l } else { 0.0 }),
        );
        self.seg_ea.clone_from(&m.seg_ea_n);
        self.seg_b.clone_from(&m.seg_b_ns);
        self.seg_mat.clone_from(&m.seg_material);
        // The drag pass takes segments 1..=n_line_seg as line and the rest as canopy.
        debug_assert!(m.seg_material[1..]
            .iter()
            .enumerate()
            .all(|(k, &mat)| (mat == 0) == (k < m.line_segments)));
        self.seg_pullout.clear();
        self.seg_pullout.extend(
            m.seg_material
                .iter()
                .map(|&k| m.materials[k as usize].pullout_n),
        );
        self.gravity = m.gravity_mps2;
        self.mat_d = [m.materials[0].diameter_m, m.materials[1].diameter_m];
        self.mat_drag = [m.materials[0].drag, m.materials[1].drag];
        self.payload_aero = Some(m.payload_aero);
        self.cos_alpha = m.angle_of_attack_rad.cos();
        self.sin_alpha = m.angle_of_attack_rad.sin();
        let (cds, scn, sca) = match m.payload_aero {
            PayloadAero::DragArea { drag_area_m2 } => (drag_area_m2, 0.0, 0.0),
            PayloadAero::SlenderBody {
                s_ref_m2,
                normal_coefficient,
                axial_coefficient,
            } => (
                0.0,
                s_ref_m2 * normal_coefficient,
                s_ref_m2 * axial_coefficient,
            ),
        };
        self.payload_drag_area = cds;
        self.payload_s_ref_cn = scn;
        self.payload_s_ref_ca = sca;
        self.bag_drag_area = m.bag_drag_area_m2;
        self.pilot_fill_time = m.pilot_fill_time_s;
        self.bridle_ea = m.bridle_ea_n;
        self.pins.clear();
        for b in [
            &mut scratch.seg_len,
            &mut scratch.seg_gx,
            &mut scratch.seg_gy,
            &mut scratch.tension,
        ] {
            b.clear();
            b.resize(n + 3, 0.0);
        }
        // Padded for the wind's groups of four (see `derivative_body`).
        scratch.wind_x.clear();
        scratch.wind_x.resize(n + 2 + WIND_GROUP, 0.0);
        scratch.random_wind_t_bits = None;
    }

    /// Refresh the air-dependent factors (density and kinematic viscosity at the payload's
    /// height; called once per full step).
    pub fn set_air(&mut self, air: &Air) {
        let rho = air.density_kgm3;
        let nu = air.kinematic_viscosity_m2s;
        self.half_rho = 0.5 * rho;
        for m in 0..2 {
            self.mat_half_rho_d[m] = 0.5 * rho * self.mat_d[m];
            self.mat_d_over_nu[m] = self.mat_d[m] / nu;
        }
    }

    pub fn bag(&self) -> usize {
        self.n_seg + 1
    }

    pub fn pilot(&self) -> usize {
        self.n_seg + 2
    }
}

/// C_N and C_T of material `m` at normal and tangential relative speeds `vn`, `vt` (>= 0).
#[inline(always)]
fn coefficients(p: &ChainParams, m: usize, vn: f64, vt: f64) -> (f64, f64) {
    match p.mat_drag[m] {
        DragCoefficients::Webster => {
            let k = p.mat_d_over_nu[m];
            (webster_normal(k * vn), webster_tangential(k * vt))
        }
        DragCoefficients::Constant { normal, tangential } => (normal, tangential),
    }
}

/// 1/2 rho d times the wetted length of node i (half of each adjacent segment).
#[inline(always)]
fn wetted(half_rho_d: f64, seg_len: &[f64], i: usize) -> f64 {
    half_rho_d * (0.5 * seg_len[i] + 0.5 * seg_len[i + 1])
}

/// The relative air velocity of a node split along its tangent.
#[derive(Clone, Copy)]
struct Split {
    /// Tangential part (vector).
    ax: f64,
    ay: f64,
    /// Normal part (vector).
    nx: f64,
    ny: f64,
    /// Magnitudes of the normal and tangential parts.
    vn: f64,
    vt: f64,
}

/// Split the relative air velocity (ux, uy) along the tangent (tx, ty) (not normalised). A zero
/// tangent (coincident neighbours, measure zero) has no direction: all of the relative velocity
/// is then normal.
#[inline(always)]
fn split(tx: f64, ty: f64, ux: f64, uy: f64) -> Split {
    let tl2 = (tx * tx + ty * ty).max(f64::MIN_POSITIVE);
    let itl = 1.0 / tl2.sqrt();
    let (tx, ty) = (tx * itl, ty * itl);
    let c = ux * tx + uy * ty;
    let (ax, ay) = (c * tx, c * ty);
    Split {
        ax,
        ay,
        nx: ux - ax,
        ny: uy - ay,
        // In the plane |v_N| = |u x t| for a unit t: no square root.
        vn: (ux * ty - uy * tx).abs(),
        vt: c.abs(),
    }
}

/// Force on line/canopy node `i` (1..=nd) from its segments and its drag, in full generality:
/// the one-sided tangent at the last deployed node, both materials' halves at the node where
/// line and canopy meet (`nl`), and the drag model's every regime. The vectorised node pass
/// computes the same expression for the common case; this is its exact fallback. Inlined at its
/// three call sites (it runs twice per derivative): the call's spills and reloads were a fifth
/// of its cost.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn node_force_exact(
    p: &ChainParams,
    s: &Scratch,
    i: usize,
    nd: usize,
    nl: usize,
    px: &[f64],
    py: &[f64],
    vx: &[f64],
    vy: &[f64],
) -> (f64, f64) {
    let (tx, ty) = if i < nd {
        (px[i + 1] - px[i - 1], py[i + 1] - py[i - 1])
    } else {
        (px[nd] - px[nd - 1], py[nd] - py[nd - 1])
    };
    let sp = split(tx, ty, s.wind_x[i] - vx[i], -vy[i]);
    let sl = &s.seg_len;
    let (an, at) = if i == nl && nl >= 1 && nl < nd {
        let (cnl, ctl) = coefficients(p, 0, sp.vn, sp.vt);
        let (cnr, ctr) = coefficients(p, 1, sp.vn, sp.vt);
        let fl = p.mat_half_rho_d[0] * (0.5 * sl[i]);
        let fr = p.mat_half_rho_d[1] * (0.5 * sl[i + 1]);
        ((cnl * fl + cnr * fr) * sp.vn, (ctl * fl + ctr * fr) * sp.vt)
    } else {
        let m = usize::from(i > nl);
        let f = wetted(p.mat_half_rho_d[m], sl, i);
        let (cn, ct) = coefficients(p, m, sp.vn, sp.vt);
        (cn * f * sp.vn, ct * f * sp.vt)
    };
    (
        s.seg_gx[i + 1] - s.seg_gx[i] + an * sp.nx + at * sp.ax,
        s.seg_gy[i + 1] - s.seg_gy[i] + an * sp.ny + at * sp.ay,
    )
}

/// Tension vectors of segments k = 1..n-1 between nodes k-1 and k (n = `px.len()`; index 0
/// untouched), and each segment's length and tension. A function of its own so that its slices
/// are parameters: Rust marks `&mut` parameters as aliasing nothing, which spares the vectoriser
/// its run-time overlap checks between every output and every input (hundreds of instructions
/// per call when the loop was written inline on slices of the structs' fields).
#[inline(always)]
fn segment_pass(
    [px, py, vx, vy]: [&[f64]; 4],
    [l0s, il0s, eas, bs]: [&[f64]; 4],
    seg_len: &mut [f64],
    tension: &mut [f64],
    gxs: &mut [f64],
    gys: &mut [f64],
) {
    let n = px.len();
    let (py, vx, vy) = (&py[..n], &vx[..n], &vy[..n]);
    let (l0s, il0s, eas, bs) = (&l0s[..n], &il0s[..n], &eas[..n], &bs[..n]);
    let (seg_len, tension, gxs, gys) = (
        &mut seg_len[..n],
        &mut tension[..n],
        &mut gxs[..n],
        &mut gys[..n],
    );
    for k in 1..n {
        let dx = px[k] - px[k - 1];
        let dyy = py[k] - py[k - 1];
        let l = (dx * dx + dyy * dyy).sqrt();
        seg_len[k] = l;
        let dot = dx * (vx[k] - vx[k - 1]) + dyy * (vy[k] - vy[k - 1]);
        let inv_l = if l > 0.0 { 1.0 / l } else { 0.0 };
        // Tension-only: max(0, EA eps + B eps') while l > l0, else 0 (no push, no damping).
        let eps = (l - l0s[k]) * il0s[k];
        let t = (eas[k] * eps + bs[k] * dot * il0s[k] * inv_l).max(0.0);
        let tn = if l > l0s[k] { t } else { 0.0 };
        tension[k] = tn;
        let g = tn * inv_l;
        gxs[k] = g * dx;
        gys[k] = g * dyy;
    }
}

/// The constants of one material run of the node pass.
#[derive(Clone, Copy)]
struct NodeRun {
    /// 1/2 rho d of the material.
    hrd: f64,
    /// d / nu (Reynolds number per m/s; 0 for constant coefficients).
    k: f64,
    /// C_N above and below the critical Reynolds number, and C_T.
    cn_hi: f64,
    cn_lo: f64,
    ct: f64,
    g: f64,
}

/// Accelerations of the nodes j = 0..len of one material run taken as interior nodes with the
/// material's constant regimes (`pos` holds the run's nodes and one neighbour on each side,
/// `seg_len` and `seg_g` the segments from the left neighbour's on). Returns non-zero if a node
/// is in a Webster power-law regime (the caller redoes those exactly). A function of its own
/// for the same reason as [`segment_pass`]: parameters carry the no-alias facts.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn node_pass(
    c: NodeRun,
    [pxs, pys]: [&[f64]; 2],
    [vxs, vys, wxs]: [&[f64]; 3],
    sls: &[f64],
    [gxs, gys]: [&[f64]; 2],
    ims: &[f64],
    fxs: &mut [f64],
    fys: &mut [f64],
) -> u64 {
    let len = ims.len();
    let (pxs, pys) = (&pxs[..len + 2], &pys[..len + 2]);
    let (vxs, vys, wxs) = (&vxs[..len], &vys[..len], &wxs[..len]);
    let (sls, gxs, gys) = (&sls[..len + 1], &gxs[..len + 1], &gys[..len + 1]);
    let (fxs, fys) = (&mut fxs[..len], &mut fys[..len]);
    let mut power_law = 0u64;
    for j in 0..len {
        let tx = pxs[j + 2] - pxs[j];
        let ty = pys[j + 2] - pys[j];
        let (ux, uy) = (wxs[j] - vxs[j], -vys[j]);
        let sp = split(tx, ty, ux, uy);
        let f = c.hrd * (0.5 * sls[j] + 0.5 * sls[j + 1]);
        let (rn, rt) = (c.k * sp.vn, c.k * sp.vt);
        let cn = if rn > RN_CRITICAL { c.cn_hi } else { c.cn_lo };
        power_law |= u64::from(rn <= RN_POWER_LAW_MAX) | u64::from(rt <= RT_POWER_LAW_MAX);
        let (an, at) = (cn * f * sp.vn, c.ct * f * sp.vt);
        let fxj = gxs[j + 1] - gxs[j] + an * sp.nx + at * sp.ax;
        let fyj = gys[j + 1] - gys[j] + an * sp.ny + at * sp.ay;
        fxs[j] = fxj * ims[j];
        fys[j] = fyj * ims[j] - c.g;
    }
    power_law
}

/// The segment pass over the deployed segments 1..=nd, with no segment before node 0 and none
/// beyond the last deployed node (the pull-out link is added apart): `s.seg_gx` and
/// `s.seg_gy` hold each node's neighbours' pulls from index 0 to nd + 1.
#[inline(always)]
pub(super) fn deployed_tensions(
    p: &ChainParams,
    s: &mut Scratch,
    [px, py, vx, vy]: [&[f64]; 4],
    nd: usize,
) {
    let Scratch {
        seg_len,
        tension,
        seg_gx,
        seg_gy,
        ..
    } = s;
    segment_pass(
        [&px[..=nd], &py[..=nd], &vx[..=nd], &vy[..=nd]],
        [
            &p.seg_l0[..=nd],
            &p.seg_inv_l0[..=nd],
            &p.seg_ea[..=nd],
            &p.seg_b[..=nd],
        ],
        &mut seg_len[..=nd],
        &mut tension[..=nd],
        &mut seg_gx[..=nd],
        &mut seg_gy[..=nd],
    );
    let gxs = &mut seg_gx[..nd + 2];
    let gys = &mut seg_gy[..nd + 2];
    gxs[0] = 0.0;
    gys[0] = 0.0;
    gxs[nd + 1] = 0.0;
    gys[nd + 1] = 0.0;
}

/// The bridle between the bag and the pilot: its pull added to both ends' forces; returns its
/// tension.
#[inline(always)]
pub(super) fn bridle(
    p: &ChainParams,
    [px, py, vx, vy]: [&[f64]; 4],
    fx: &mut [f64],
    fy: &mut [f64],
) -> f64 {
    let (bag, pilot) = (p.n_seg + 1, p.n_seg + 2);
    let dx = px[pilot] - px[bag];
    let dyy = py[pilot] - py[bag];
    let l = (dx * dx + dyy * dyy).sqrt();
    let dot = dx * (vx[pilot] - vx[bag]) + dyy * (vy[pilot] - vy[bag]);
    let l0 = p.bridle_l0;
    let tn = spring_tension(p.bridle_ea, p.bridle_b, l0, 1.0 / l0, l, dot);
    if tn > 0.0 {
        let g = tn / l;
        fx[bag] += g * dx;
        fy[bag] += g * dyy;
        fx[pilot] -= g * dx;
        fy[pilot] -= g * dyy;
    }
    tn
}

/// The state's blocks [x | y | vx | vy] and the derivative's [vx | vy | ax | ay], each
/// `n` long, with the derivative's position blocks filled (the velocities).
#[allow(clippy::type_complexity)]
#[inline(always)]
pub(super) fn blocks<'a>(
    y: &'a [f64],
    dy: &'a mut [f64],
    n: usize,
) -> ([&'a [f64]; 4], [&'a mut [f64]; 4]) {
    let (px, rest) = y.split_at(n);
    let (py, rest) = rest.split_at(n);
    let (vx, vy) = rest.split_at(n);
    let (dpx, rest) = dy.split_at_mut(n);
    let (dpy, rest) = rest.split_at_mut(n);
    let (fx, fy) = rest.split_at_mut(n);
    dpx.copy_from_slice(vx);
    dpy.copy_from_slice(vy);
    ([px, py, vx, vy], [dpx, dpy, fx, fy])
}

/// Tension of a tension-only spring-damper of rest length `l0` (1/l0 = `inv_l0`), current
/// length `l`, separation rate `dot` = (r_j - r_i).(v_j - v_i): max(0, EA eps + B eps') while
/// l > l0, zero (no push, no damping) while slack.
#[inline(always)]
fn spring_tension(ea: f64, b: f64, l0: f64, inv_l0: f64, l: f64, dot: f64) -> f64 {
    if l > l0 {
        let eps = (l - l0) * inv_l0;
        let eps_rate = dot * inv_l0 / l;
        (ea * eps + b * eps_rate).max(0.0)
    } else {
        0.0
    }
}

/// Which compiled copy of the stepping code runs. The build stays generic x86-64 (SSE2) so
/// that one binary runs on every node of a cluster; where the CPU has AVX2 and FMA, a copy of
/// the same code compiled for them is chosen at run time (4 doubles per instruction). Rust
/// never contracts a multiply and an add into an FMA unless asked (`mul_add`), and the other
/// operations (add, multiply, divide, square root, max) are exactly rounded in either
/// instruction set, so both copies give bit-identical results (`phase2_kernels.rs` checks
/// this on full runs); the choice only changes the speed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// Generic x86-64 / any target.
    Generic,
    /// AVX2 + FMA (x86-64 only, chosen when the CPU has both).
    Avx2,
}

impl Kernel {
    /// The fastest kernel this CPU runs (what every workspace starts with).
    pub fn detect() -> Kernel {
        if Kernel::Avx2.is_supported() {
            Kernel::Avx2
        } else {
            Kernel::Generic
        }
    }

    /// Whether this CPU runs this kernel.
    pub fn is_supported(self) -> bool {
        match self {
            Kernel::Generic => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx2 => false,
        }
    }
}

/// The kernel of a [`ChainParams`]: one the CPU runs, by construction (the AVX2 copy is
/// `unsafe` to call on a CPU without AVX2 and FMA, so the field is private and set only through
/// [`ChainParams::set_kernel`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct SupportedKernel(Kernel);

impl Default for SupportedKernel {
    fn default() -> Self {
        SupportedKernel(Kernel::detect())
    }
}

/// y' = f(t, y) for the chain. `t` is phase-2 time.
pub fn derivative(p: &ChainParams, s: &mut Scratch, t: f64, y: &[f64], dy: &mut [f64]) {
    match p.kernel() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `ChainParams` holds Avx2 only when the CPU has AVX2 and FMA.
        Kernel::Avx2 => unsafe { derivative_avx2(p, s, t, y, dy) },
        _ => derivative_body(p, s, t, y, dy),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn derivative_avx2(p: &ChainParams, s: &mut Scratch, t: f64, y: &[f64], dy: &mut [f64]) {
    derivative_body(p, s, t, y, dy)
}

#[inline(always)]
fn derivative_body(p: &ChainParams, s: &mut Scratch, t: f64, y: &[f64], dy: &mut [f64]) {
    let n = p.n_nodes;
    assert!(y.len() == 4 * n && dy.len() == 4 * n && s.seg_len.len() == n);
    assert!(p.inv_mass.len() == n && p.seg_l0.len() == p.n_seg + 1);
    assert!(p.seg_mat.len() == p.n_seg + 1 && s.seg_gx.len() == n && s.seg_gy.len() == n);
    let ([px, py, vx, vy], [dpx, dpy, fx, fy]) = blocks(y, dy, n);
    let nd = p.n_dep.min(p.n_seg);
    let bag = p.n_seg + 1;
    let pilot = p.n_seg + 2;
    let g = p.gravity;
    // Every force slot is assigned before it is added to: the payload from segment 1, nodes
    // 1..=nd by the node pass, the stowed nodes zeroed at the end, the bag and pilot here.
    fx[bag] = 0.0;
    fy[bag] = 0.0;
    fx[pilot] = 0.0;
    fy[pilot] = 0.0;
    if p.windy {
        let w = &p.wind;
        let t_wind = p.wind_t0 + t;
        if s.random_wind_t_bits != Some(t_wind.to_bits()) {
            s.random_wind_t_bits = Some(t_wind.to_bits());
            s.random_wind_x = w.random_x(t_wind);
        }
        let random = s.random_wind_x;
        // The payload and the deployed nodes, then the bag and the pilot (adjacent), in whole
        // groups of four so that the vector code covers every node: the groups run past the
        // last deployed node into stowed slots (never read: stowed nodes ride in the bag and
        // feel no air) and past the pilot into `wind_x`'s padding, reading heights beyond the
        // last node from the next block of `y` (finite, and the results are never read).
        let heights = &y[n..];
        let wind_x = &mut s.wind_x[..];
        assert!(wind_x.len() >= bag + WIND_GROUP && heights.len() >= bag + WIND_GROUP);
        let deployed = (nd + 1).div_ceil(WIND_GROUP) * WIND_GROUP;
        w.fill_velocity_x(&heights[..deployed], random, &mut wind_x[..deployed]);
        if deployed < n {
            let ends = bag..bag + WIND_GROUP;
            w.fill_velocity_x(&heights[ends.clone()], random, &mut wind_x[ends]);
        }
    }
    // Deployed segments k = 1..=nd between nodes k-1 and k: tension vectors first (no
    // loop-carried dependency), node sums afterwards.
    deployed_tensions(p, s, [px, py, vx, vy], nd);
    let wind_x = &s.wind_x[..n];
    fx[0] = s.seg_gx[1];
    fy[0] = s.seg_gy[1];

    // Line and canopy nodes 1..=nd: segment forces plus drag from the adjacent deployed
    // half-segments, in one branch-free pass per material run (the drag model's match and the
    // material lookups leave the loop). The pass takes every node as interior with its
    // material's constant regimes; the few nodes where that is not the whole story are redone
    // exactly afterwards by `node_force_exact` (same operations in the same order, so a node
    // both paths cover gets the same bits): the last deployed node (one-sided tangent, no right
    // half), the node where line and canopy meet (two materials) and any node whose Reynolds
    // numbers sit in a Webster power-law regime.
    if nd >= 1 {
        s.seg_len[nd + 1] = 0.0;
        let nl = p.n_line_seg.min(nd);
        for (m, first, last) in [(0usize, 1usize, nl), (1, nl + 1, nd)] {
            if first > last {
                continue;
            }
            let hrd = p.mat_half_rho_d[m];
            let (webster, k, cn_hi, cn_lo, ct) = match p.mat_drag[m] {
                DragCoefficients::Webster => (
                    true,
                    p.mat_d_over_nu[m],
                    CN_SUPERCRITICAL,
                    CN_SUBCRITICAL,
                    CT_HIGH,
                ),
                DragCoefficients::Constant { normal, tangential } => {
                    (false, 0.0, normal, normal, tangential)
                }
            };
            let power_law = node_pass(
                NodeRun {
                    hrd,
                    k,
                    cn_hi,
                    cn_lo,
                    ct,
                    g,
                },
                [&px[first - 1..last + 2], &py[first - 1..last + 2]],
                [&vx[first..=last], &vy[first..=last], &wind_x[first..=last]],
                &s.seg_len[first..last + 2],
                [&s.seg_gx[first..last + 2], &s.seg_gy[first..last + 2]],
                &p.inv_mass[first..=last],
                &mut fx[first..=last],
                &mut fy[first..=last],
            );
            if webster && power_law != 0 {
                for i in first..=last {
                    let (tx, ty) = (px[i + 1] - px[i - 1], py[i + 1] - py[i - 1]);
                    let sp = split(tx, ty, wind_x[i] - vx[i], -vy[i]);
                    if k * sp.vn <= RN_POWER_LAW_MAX || k * sp.vt <= RT_POWER_LAW_MAX {
                        let (fxi, fyi) = node_force_exact(p, s, i, nd, nl, px, py, vx, vy);
                        (fx[i], fy[i]) = (fxi * p.inv_mass[i], fyi * p.inv_mass[i] - g);
                    }
                }
            }
        }
        if nl >= 1 && nl < nd {
            let (fxi, fyi) = node_force_exact(p, s, nl, nd, nl, px, py, vx, vy);
            (fx[nl], fy[nl]) = (fxi * p.inv_mass[nl], fyi * p.inv_mass[nl] - g);
        }
        // The last deployed node stays a force: the pull-out link and the bag add to it below.
        (fx[nd], fy[nd]) = node_force_exact(p, s, nd, nd, nl, px, py, vx, vy);
    }

    // Pull-out resistance between the last deployed node and the bag, while they separate.
    s.pullout_force = 0.0;
    if !p.stretched {
        let j = nd;
        let rx = px[bag] - px[j];
        let ry = py[bag] - py[j];
        let sep = rx * (vx[bag] - vx[j]) + ry * (vy[bag] - vy[j]);
        let d2 = rx * rx + ry * ry;
        if sep > 0.0 && d2 > 0.0 {
            let f = p.seg_pullout[nd + 1];
            let g = f / d2.sqrt();
            fx[j] += g * rx;
            fy[j] += g * ry;
            fx[bag] -= g * rx;
            fy[bag] -= g * ry;
            s.pullout_force = f;
        }
    }

    // Bridle: bag to pilot.
    s.bridle_tension = bridle(p, [px, py, vx, vy], fx, fy);

    // Bag drag (constant drag area) and pilot axial force (drag area ramped over the fill time).
    {
        let ux = wind_x[bag] - vx[bag];
        let uy = -vy[bag];
        let c = p.half_rho * p.bag_drag_area * (ux * ux + uy * uy).sqrt();
        fx[bag] += c * ux;
        fy[bag] += c * uy;
        let ramp = if p.pilot_fill_time > 0.0 {
            (t / p.pilot_fill_time).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let ux = wind_x[pilot] - vx[pilot];
        let uy = -vy[pilot];
        let c = p.half_rho * p.pilot_drag_area * ramp * (ux * ux + uy * uy).sqrt();
        fx[pilot] += c * ux;
        fy[pilot] += c * uy;
    }

    // Payload aerodynamics (no line drag on the payload node).
    {
        let ux = wind_x[0] - vx[0];
        let uy = -vy[0];
        let sp2 = ux * ux + uy * uy;
        let sp = sp2.sqrt();
        if p.payload_drag_area > 0.0 {
            let c = p.half_rho * p.payload_drag_area * sp;
            fx[0] += c * ux;
            fy[0] += c * uy;
        }
        if sp > 0.0 && (p.payload_s_ref_cn != 0.0 || p.payload_s_ref_ca != 0.0) {
            // Direction of motion through the air, then the body axis at alpha from it
            // (nose-up positive) and the normal on the nose-up side.
            let (mx, my) = (-ux / sp, -uy / sp);
            let ebx = mx * p.cos_alpha - my * p.sin_alpha;
            let eby = mx * p.sin_alpha + my * p.cos_alpha;
            let (nx, ny) = (-eby, ebx);
            let q = p.half_rho * sp2;
            fx[0] += q * (p.payload_s_ref_cn * nx - p.payload_s_ref_ca * ebx);
            fy[0] += q * (p.payload_s_ref_cn * ny - p.payload_s_ref_ca * eby);
        }
    }
    s.payload_force = [fx[0], fy[0]];

    // The bag on the apex after stretch: one body.
    if p.stretched {
        let a = p.n_seg;
        let (sx, sy) = (fx[a] + fx[bag], fy[a] + fy[bag]);
        fx[a] = sx;
        fy[a] = sy;
        fx[bag] = sx;
        fy[bag] = sy;
    }

    // Accelerations of the nodes the node pass left as forces (nodes 1..nd were scaled there).
    let mut to_acceleration = |i: usize| {
        fx[i] *= p.inv_mass[i];
        fy[i] = fy[i] * p.inv_mass[i] - g;
    };
    to_acceleration(0);
    if nd >= 1 {
        to_acceleration(nd);
    }
    to_acceleration(bag);
    to_acceleration(pilot);
    // Stowed nodes ride in the bag: no derivative of their own.
    for i in (nd + 1)..=p.n_seg {
        dpx[i] = 0.0;
        dpy[i] = 0.0;
        fx[i] = 0.0;
        fy[i] = 0.0;
    }
    for &i in &p.pins {
        dpx[i] = 0.0;
        dpy[i] = 0.0;
        fx[i] = 0.0;
        fy[i] = 0.0;
    }
}

/// The chain's equations as the integrator sees them: y' = f(t, y) over the parameters and the
/// force scratch.
pub struct ChainRhs<'a> {
    pub p: &'a ChainParams,
    pub s: &'a mut Scratch,
}

impl OdeSystem<Vec<f64>> for ChainRhs<'_> {
    #[inline(always)]
    fn derivative(&mut self, t: f64, y: &Vec<f64>, dydt: &mut Vec<f64>) {
        derivative_body(self.p, self.s, t, y, dydt)
    }
}

/// One classic RK4 step of `y` (4 n_nodes long) from `t` to `t + h` with the kernel of `p`.
/// `after_k1` sees the scratch, the state at `t` and k1 (diagnostics, traces) before the later
/// stages overwrite the scratch. Returns whether every component of the new state is finite.
pub fn step<F: FnMut(&Scratch, &[f64], &[f64])>(
    rk: &mut Rk4,
    y: &mut Vec<f64>,
    p: &ChainParams,
    s: &mut Scratch,
    t: f64,
    h: f64,
    after_k1: F,
) -> bool {
    match p.kernel() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `ChainParams` holds Avx2 only when the CPU has AVX2 and FMA.
        Kernel::Avx2 => unsafe { step_avx2(rk, y, p, s, t, h, after_k1) },
        _ => step_body(rk, y, p, s, t, h, after_k1),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn step_avx2<F: FnMut(&Scratch, &[f64], &[f64])>(
    rk: &mut Rk4,
    y: &mut Vec<f64>,
    p: &ChainParams,
    s: &mut Scratch,
    t: f64,
    h: f64,
    after_k1: F,
) -> bool {
    step_body(rk, y, p, s, t, h, after_k1)
}

#[inline(always)]
fn step_body<F: FnMut(&Scratch, &[f64], &[f64])>(
    rk: &mut Rk4,
    y: &mut Vec<f64>,
    p: &ChainParams,
    s: &mut Scratch,
    t: f64,
    h: f64,
    mut after_k1: F,
) -> bool {
    // Rk4::step_observed's three calls, with `after_k1` called here rather than through a
    // wrapping closure, which the compiler left out of line (0.3 % more instructions a run).
    let mut sys = ChainRhs { p, s };
    rk.first_stage(&mut sys, t, y);
    after_k1(&*sys.s, y, rk.k1());
    rk.advance(&mut sys, t, y, h)
}

#[cfg(test)]
mod tests {
    //! The fused, vectorised node pass against a node-by-node transcription of the model's (docs/model.md) line
    //! forces (a second formulation: per-segment force vectors added to both end nodes, drag per
    //! half-segment with each half's own material and coefficients, no fast paths).
    use super::*;
    use crate::model::atmosphere;
    use crate::model::line::aero::{webster_normal, webster_tangential};
    use crate::model::EnvModel;
    use crate::scenario::Scenario;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn coefficient_pair(d: DragCoefficients, re_n: f64, re_t: f64) -> (f64, f64) {
        match d {
            DragCoefficients::Webster => (webster_normal(re_n), webster_tangential(re_t)),
            DragCoefficients::Constant { normal, tangential } => (normal, tangential),
        }
    }

    /// Accelerations (ax, ay) of nodes 1..=nd and a force scale per node, by the reference.
    fn reference(p: &ChainParams, y: &[f64], wind_x: &[f64]) -> Vec<(f64, f64, f64)> {
        let n = p.n_nodes;
        let nd = p.n_dep;
        let (px, py, vx, vy) = (&y[..n], &y[n..2 * n], &y[2 * n..3 * n], &y[3 * n..]);
        let air = atmosphere::air(py[0]);
        let (rho, nu) = (air.density_kgm3, air.kinematic_viscosity_m2s);
        let mut f = vec![(0.0, 0.0, 0.0); nd + 1];
        for k in 1..=nd {
            let (dx, dy) = (px[k] - px[k - 1], py[k] - py[k - 1]);
            let l = dx.hypot(dy);
            let l0 = p.seg_l0[k];
            let rate = (dx * (vx[k] - vx[k - 1]) + dy * (vy[k] - vy[k - 1])) / l;
            let t = if l > l0 {
                (p.seg_ea[k] * (l - l0) / l0 + p.seg_b[k] * rate / l0).max(0.0)
            } else {
                0.0
            };
            let (ex, ey) = (dx / l, dy / l);
            // Rounding scale: l - l0 carries an error of ~ulp(l), i.e. EA ulp(l) / l0 ~ EA eps
            // in the tension, and the separation rate one of ~|dv| eps.
            let dv = (vx[k] - vx[k - 1]).hypot(vy[k] - vy[k - 1]);
            let err = t + p.seg_ea[k] * l / l0 + p.seg_b[k] * dv / l0;
            f[k - 1].0 += t * ex;
            f[k - 1].1 += t * ey;
            f[k - 1].2 += err;
            f[k].0 -= t * ex;
            f[k].1 -= t * ey;
            f[k].2 += err;
        }
        for (i, fi) in f.iter_mut().enumerate().skip(1) {
            let (tx, ty) = if i < nd {
                (px[i + 1] - px[i - 1], py[i + 1] - py[i - 1])
            } else {
                (px[i] - px[i - 1], py[i] - py[i - 1])
            };
            let tl = tx.hypot(ty);
            let (tx, ty) = (tx / tl, ty / tl);
            let (ux, uy) = (wind_x[i] - vx[i], -vy[i]);
            let c = ux * tx + uy * ty;
            let (utx, uty) = (c * tx, c * ty);
            let (unx, uny) = (ux - utx, uy - uty);
            let (vn, vt) = (unx.hypot(uny), c.abs());
            // Half of segment i (left) and, except at the last deployed node, of i + 1.
            let mut halves = vec![i];
            if i < nd {
                halves.push(i + 1);
            }
            for k in halves {
                let m = p.seg_mat[k] as usize;
                let d = p.mat_d[m];
                let l = (px[k] - px[k - 1]).hypot(py[k] - py[k - 1]);
                let (cn, ct) = coefficient_pair(p.mat_drag[m], d * vn / nu, d * vt / nu);
                let q = 0.5 * rho * d * 0.5 * l;
                fi.0 += q * (cn * vn * unx + ct * vt * utx);
                fi.1 += q * (cn * vn * uny + ct * vt * uty);
                // The split of u is exact to ~eps |u|, so each part's error is ~eps |u|.
                let u = ux.hypot(uy);
                fi.2 += q * (cn + ct) * u * u;
            }
        }
        // The pull-out link on the last deployed node while it and the bag separate.
        let bag = p.bag();
        let (rx, ry) = (px[bag] - px[nd], py[bag] - py[nd]);
        if !p.stretched && rx * (vx[bag] - vx[nd]) + ry * (vy[bag] - vy[nd]) > 0.0 {
            let fp = p.seg_pullout[nd + 1];
            let r = rx.hypot(ry);
            f[nd].0 += fp * rx / r;
            f[nd].1 += fp * ry / r;
            f[nd].2 += fp;
        }
        (0..=nd)
            .map(|i| {
                let im = p.inv_mass[i];
                (
                    f[i].0 * im,
                    f[i].1 * im - p.gravity,
                    f[i].2 * im + p.gravity,
                )
            })
            .collect()
    }

    /// Random partly deployed states of the missile chain: node speeds relative to the air from
    /// mm/s (Webster's power-law regimes, R < 100) to hundreds of m/s (supercritical normal
    /// flow), slack and taut segments, the line/canopy junction deployed or not; both drag
    /// models.
    #[test]
    fn fused_node_pass_matches_a_node_by_node_reference() {
        let s = Scenario::missile_line_sail();
        let env = EnvModel::build(&s).unwrap();
        let m = LineModel::build(&s, &env).unwrap();
        let mut p = ChainParams::default();
        let mut sc = Scratch::default();
        p.resize(&m, &mut sc);
        let n = p.n_nodes;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut regimes = [0usize; 3];
        for case in 0..400 {
            // Every fourth case after line stretch (all deployed, the bag on the apex: the apex
            // itself then also carries the bag's forces and is not compared).
            p.stretched = case % 4 == 3;
            p.n_dep = if p.stretched {
                p.n_seg
            } else {
                rng.random_range(2..p.n_seg)
            };
            p.mat_drag[1] = if case % 3 == 0 {
                m.materials[1].drag
            } else {
                DragCoefficients::Constant {
                    normal: 1.1,
                    tangential: 0.03,
                }
            };
            for i in 0..n {
                p.inv_mass[i] = 1.0 / rng.random_range(0.05..5.0);
            }
            let mut y = vec![0.0; 4 * n];
            let (mut x, mut h) = (0.0, 3000.0);
            let base = [0.0, -1.0, -300.0][(case / 3) % 3] * rng.random::<f64>();
            for i in 0..n {
                let l0 = p.seg_l0.get(i).copied().unwrap_or(1.0);
                // Segments from 95 % to 101 % of their rest length, at random angles.
                let a: f64 = rng.random_range(-0.6..0.6);
                // Every other case all slack (no tension: the drag alone is compared, at any
                // speed); otherwise taut and slack mixed.
                let stretch = if case % 2 == 0 { 0.999 } else { 1.01 };
                let l = l0 * rng.random_range(0.95..stretch);
                x -= l * a.cos();
                h += l * a.sin();
                y[i] = x;
                y[n + i] = h;
                let scale = [1e-3, 1.0, 300.0][rng.random_range(0..3)];
                y[2 * n + i] = base + scale * rng.random_range(-1.0..1.0);
                y[3 * n + i] = scale * rng.random_range(-1.0..1.0);
            }
            p.set_air(&atmosphere::air(y[n]));
            let mut dy = vec![0.0; 4 * n];
            derivative(&p, &mut sc, 0.0, &y, &mut dy);
            let r = reference(&p, &y, &sc.wind_x);
            let compared = if p.stretched { p.n_dep - 1 } else { p.n_dep };
            for (i, &(ax, ay, scale)) in r.iter().enumerate().take(compared + 1).skip(1) {
                // Each side is a few dozen correctly rounded operations whose errors `scale`
                // bounds term by term (see `reference`): agreement to 64 eps of it. A wrong
                // regime, half-segment or material is off by more than 1e-3 of the drag.
                let tol = 64.0 * f64::EPSILON * scale;
                assert!(
                    (dy[2 * n + i] - ax).abs() <= tol && (dy[3 * n + i] - ay).abs() <= tol,
                    "case {case} node {i} of {}: ({}, {}) against ({ax}, {ay})",
                    p.n_dep,
                    dy[2 * n + i],
                    dy[3 * n + i]
                );
                let air = atmosphere::air(y[n]);
                let d = p.mat_d[p.seg_mat[i] as usize] / air.kinematic_viscosity_m2s;
                let re = d * y[2 * n + i].hypot(y[3 * n + i]);
                regimes[usize::from(re >= 100.0) + usize::from(re >= 1e5)] += 1;
            }
        }
        println!("nodes by Reynolds regime (< 100, < 1e5, above): {regimes:?}");
        // Every regime was visited often.
        assert!(regimes.iter().all(|&c| c > 500), "{regimes:?}");
    }
}
