#!/usr/bin/env python3
"""The line model beside MoorDyn (2.7.2, from PyPI), the lumped-mass mooring-line code a user
would pick instead: speed and accuracy on one case, from one invocation.

The case: one line of 50 segments pinned at its upper end, an end mass at the other, released
at rest from 60 degrees off the vertical in calm air, RK4 with the same step in both codes.
The line stays taut throughout (checked), so the conventions that differ only while a segment
is slack (MoorDyn damps a slack segment and lets damping push; this engine does neither) do
not enter.

- Accuracy: the end mass's position every 0.01 s over 1 s against MoorDyn's, within a
  tolerance derived from the conventions that still differ (see `tolerance`).
- Speed: CPU nanoseconds per segment per RK4 step of each code on the same case; their ratio,
  MoorDyn over ours, is printed, and with --min-ratio the script fails (exit 1) when it falls
  below that bound (a gross regression of the line model, or a MoorDyn grown much faster).

Our side runs `airdrop simulate` on a scenario that starts the line laid out
(`deployment.laid_out_angle_deg`) with its payload node pinned (`deployment.pinned_nodes`);
its trace (Parquet, read with polars) gives the end mass's path and every segment's tension.

MoorDyn is 3-D with water in z < 0: the plane of the swing is its x-z plane, the line hangs
100 m below the surface in a 10 km deep sea, and its fluid is air by products: MoorDyn's drag
is 1/2 rho C_d (...), so a fluid of density RHO_MD = 1e-6 kg/m^3 with every coefficient scaled
by rho_air / RHO_MD has exactly air's drag and a buoyancy (1e-6 relative to the weight of air
displaced, itself 4e-4 of the line's weight) below any figure here. Added mass is set to 0
(the engine has none). MoorDyn lays a line out on its elastic catenary; a copy of the system
without gravity (where that solve fails and the line is laid straight at its rest length, as
ours) is initialised, its state saved and loaded into the real one.

Usage: scripts/bench-vs-moordyn.py [--airdrop target/release/airdrop] [--min-ratio R] [--json]
Needs: moordyn==2.7.2 and polars (e.g. `pip install moordyn==2.7.2 polars`).
"""

import argparse
import importlib.metadata
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

import moordyn
import polars as pl

# ---- The case (SI units) ----
SEGMENTS = 50
LINE_SEGMENTS = 40  # the engine's line; the other 10 are a "canopy" of the same material
LENGTH_M = 10.0
MU_KGPM = 0.05
DIAMETER_M = 0.005
EA_N = 2.0e4
ZETA = 0.1
CN = 1.2  # normal drag coefficient
CT = 0.02  # tangential, on d times the length (MoorDyn's CdAx is on pi d: CT / pi)
END_MASS_KG = 2.0
END_DRAG_AREA_M2 = 0.01
ANGLE_DEG = -30.0  # the chord from the pinned end, below the forward horizontal
DT_S = 1.0e-4
G = 9.80665
# A bridle of negligible stiffness to a pinned pilot: the engine's chain always has one.
BRIDLE_MASS_KG = 1.0e-6
BRIDLE_EA_N = 1.0e-9
# The engine's air at the pinned end (0 m, ISA sea level, docs/model.md).
RHO_AIR = 101_325.0 / (287.052_874_247 * 288.15)
RHO_MD = 1.0e-6
HORIZON_S = 1.0
SAMPLE_S = 0.01

SEG_L0 = LENGTH_M / SEGMENTS
# Damping coefficient of a segment, B = 2 zeta m_b sqrt(EA / mu) (docs/model.md): the engine
# derives it from zeta; MoorDyn's BA (N s) is the same quantity (T_d = BA l' / l0 in both).
SEG_B_NS = 2.0 * ZETA * MU_KGPM * SEG_L0 * math.sqrt(EA_N / MU_KGPM)


def scenario_toml(duration_s, drag_scale=1.0):
    """The case as an engine scenario; `drag_scale` multiplies the line's drag coefficients."""
    canopy_len = SEG_L0 * (SEGMENTS - LINE_SEGMENTS)
    line_len = SEG_L0 * LINE_SEGMENTS
    n = SEGMENTS
    return f"""
name = "taut-pendulum"
[environment]
drop_altitude_m = 0.0
airspeed_kmh = 1.0e-9     # a laid-out line moves with the payload: at rest, near enough
flying_angle_deg = 0.0
gravity_mps2 = {G}
[payload]
mass_kg = 1.0
angle_of_attack_deg = 0.0
aero_model = "drag_area"
drag_area_m2 = 0.0
length_m = 1.0
[wind]
gust_max_mps = 0.0
gust_direction_deg = 0.0
random_max_mps = 0.0
random_knot_spacing_s = 0.5
[line]
count = 1
length_m = {line_len!r}
mass_kg = {MU_KGPM * line_len!r}
diameter_m = {DIAMETER_M}
ea_n = {EA_N}
breaking_force_n = 1.0e6
damping_ratio = {ZETA}
pullout_resistance_n = 0.0
segments = {LINE_SEGMENTS}
drag_model = "constant"
normal_drag_coefficient = {CN * drag_scale!r}
tangential_drag_coefficient = {CT * drag_scale!r}
[canopy]
length_m = {canopy_len!r}
mass_kg = {MU_KGPM * canopy_len!r}
pullout_resistance_n = 0.0
fabric_density_kgm3 = 1000.0
diameter_m = {DIAMETER_M}
ea_n = {EA_N}
segments = {SEGMENTS - LINE_SEGMENTS}
[bag]
mass_kg = {END_MASS_KG}
drag_area_m2 = {END_DRAG_AREA_M2}
gap_m = 0.0
[bridle]
length_m = 1.0
mass_kg = {BRIDLE_MASS_KG}
ea_n = {BRIDLE_EA_N}
damping_ratio = 0.0
[pilot]
mass_kg = 1.0
diameter_m = 1.0
axial_coefficient = 0.0
fill_time_s = 0.0
[deployment]
mode = "free"
laid_out_angle_deg = {ANGLE_DEG}
pinned_nodes = [0, {n + 2}]
after_stretch_s = {duration_s!r}
line_sail_threshold = 1.0
[solver]
dt_s = 0.001
time_limit_s = 1.0
after_clear_s = 0.1
line_dt_s = {DT_S}
line_time_limit_s = {duration_s + 1.0!r}
reduce_line_dt = false
"""


def moordyn_input(dt_s, gravity):
    s = RHO_AIR / RHO_MD
    ang = math.radians(ANGLE_DEG)
    xe, ze = LENGTH_M * math.cos(ang), -100.0 + LENGTH_M * math.sin(ang)
    # The end point carries the bag and half the bridle (the engine's bag body on the apex).
    m_end = END_MASS_KG + 0.5 * BRIDLE_MASS_KG
    return f"""--------------------- MoorDyn Input File ------------------------------------
taut pendulum (scripts/bench-vs-moordyn.py)
----------------------- LINE TYPES ------------------------------------------
TypeName   Diam    Mass/m     EA     BA/-zeta    EI    Cd     Ca     CdAx    CaAx
(name)     (m)     (kg/m)     (N)    (N-s/-)     (N-m^2) (-)  (-)    (-)     (-)
line  {DIAMETER_M!r}  {MU_KGPM!r}  {EA_N!r}  {SEG_B_NS!r}  0  {CN * s!r}  0  {CT / math.pi * s!r}  0
---------------------- POINTS --------------------------------
ID  Attachment  X    Y    Z     M      V       CdA   CA
(#)  (-)       (m)  (m)  (m)  (kg)   (m^3)    (m^2)  (-)
1    Fixed  0  0  -100  0  0  0  0
2    Free  {xe!r}  0  {ze!r}  {m_end!r}  0  {END_DRAG_AREA_M2 * s!r}  0
---------------------- LINES --------------------------------------
ID   LineType  AttachA  AttachB  UnstrLen  NumSegs  LineOutputs
(#)   (name)    (#)      (#)       (m)       (-)       (-)
1     line       1        2        {LENGTH_M!r}        {SEGMENTS}        -
---------------------- OPTIONS -----------------------------------------
{dt_s!r}   dtM
{gravity!r}  g
10000    WtrDpth
{RHO_MD!r}     WtrDnsty
RK4      tScheme
0        TmaxIC
1        disableOutput
----------------------- OUTPUTS ----------------------------------------
END
------------------------- need this line --------------------------------------
"""


def quiet_create(path):
    """moordyn.Create, its banner (printed by the C++ library before any verbosity can be
    set) sent to /dev/null."""
    sys.stdout.flush()
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        sysm = moordyn.Create(path)
        moordyn.SetVerbosity(sysm, moordyn.LEVEL_ERR)
        return sysm
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


def moordyn_system(tmp):
    """The case in MoorDyn, laid out straight at rest (see the module doc)."""
    p0 = os.path.join(tmp, "md-nogravity.txt")
    p1 = os.path.join(tmp, "md.txt")
    st = os.path.join(tmp, "md-straight.state")
    with open(p0, "w") as f:
        f.write(moordyn_input(DT_S, 0.0))
    with open(p1, "w") as f:
        f.write(moordyn_input(DT_S, G))
    a = quiet_create(p0)
    moordyn.Init_NoIC(a, [], [])
    moordyn.SaveState(a, st)
    moordyn.Close(a)
    b = quiet_create(p1)
    moordyn.Init_NoIC(b, [], [])
    moordyn.LoadState(b, st)
    return b


def moordyn_path(tmp):
    """End-point positions (engine frame: x forward, y up) every SAMPLE_S over HORIZON_S."""
    sysm = moordyn_system(tmp)
    pt = moordyn.GetPoint(sysm, 2)
    k = round(HORIZON_S / SAMPLE_S)
    ang = math.radians(ANGLE_DEG)
    out = [(LENGTH_M * math.cos(ang), LENGTH_M * math.sin(ang))]
    t = 0.0
    for j in range(1, k + 1):
        t_next = j * SAMPLE_S
        moordyn.Step(sysm, [], [], t, t_next - t)
        t = t_next
        x, _, z = moordyn.GetPointPos(pt)
        out.append((x, z + 100.0))
    moordyn.Close(sysm)
    return out


def moordyn_cpu_ns(tmp, duration_s):
    """MoorDyn's CPU time per segment per step over `duration_s` of the case."""
    sysm = moordyn_system(tmp)
    t0 = time.process_time()
    moordyn.Step(sysm, [], [], 0.0, duration_s)
    cpu = time.process_time() - t0
    moordyn.Close(sysm)
    return 1e9 * cpu / (round(duration_s / DT_S) * SEGMENTS)


def airdrop(exe, tmp, name, duration_s, trace=False, drag_scale=1.0):
    path = os.path.join(tmp, name + ".toml")
    with open(path, "w") as f:
        f.write(scenario_toml(duration_s, drag_scale))
    cmd = [exe, "simulate", path, "--json"]
    tr = os.path.join(tmp, name + ".parquet")
    if trace:
        cmd += ["--trace", tr]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    summary = json.loads(out)
    if summary.get("status") != "ok":
        sys.exit(f"bench-vs-moordyn: airdrop run {name} ended {summary.get('status')}: {out}")
    return summary, (tr if trace else None), cpu


# The first tension front's transit down the line, L / sqrt(EA / mu) (16 ms): ahead of it the
# nodes fall together at g and their segments keep their rest length, without tension.
FRONT_S = LENGTH_M / math.sqrt(EA_N / MU_KGPM)


def taut_check(df):
    """Segments without tension after t = 0: where the two codes' conventions differ. The
    engine's tension is max(0, EA eps + B eps') while l > l0, else 0; MoorDyn's is EA eps
    while l > l0, else 0, plus B eps' always, unclamped. So in a segment the engine gives no
    tension the two differ by at most B |eps'|, nowhere else. Returns the number of such
    segment-steps, the last time of one, and B max |eps'| over them (eps' by central
    differences of consecutive steps: the trace keeps every step)."""
    seg = (
        df.filter(pl.col("node") <= SEGMENTS)
        .sort(["t_s", "node"])
        .with_columns(
            dx=pl.col("x_m").shift(-1).over("t_s") - pl.col("x_m"),
            dy=pl.col("y_m").shift(-1).over("t_s") - pl.col("y_m"),
        )
        .filter(pl.col("node") < SEGMENTS)
        .with_columns(strain=(pl.col("dx") ** 2 + pl.col("dy") ** 2).sqrt() / SEG_L0 - 1.0)
        .sort(["node", "t_s"])
        .with_columns(
            rate=(pl.col("strain").shift(-1) - pl.col("strain").shift(1)).over("node")
            / (2.0 * DT_S)
        )
        .filter(pl.col("t_s") > 0.0)
    )
    slack = seg.filter(pl.col("tension_n") <= 0.0)
    if slack.height == 0:
        return 0, 0.0, 0.0
    return slack.height, slack["t_s"].max(), SEG_B_NS * slack["rate"].abs().max()


def engine_path(trace):
    """End-mass (apex) positions every SAMPLE_S, the largest segment tension over every step
    (the trace keeps every step: each row is a step's starting state), and `taut_check`."""
    df = pl.read_parquet(trace).filter(pl.col("phase") == 2)
    seg = df.filter(pl.col("node") < SEGMENTS)
    t_max = seg["tension_n"].max()
    apex = df.filter(pl.col("node") == SEGMENTS).sort("t_s")
    k = round(HORIZON_S / SAMPLE_S)
    every = round(SAMPLE_S / DT_S)
    xs, ys = apex["x_m"].to_list(), apex["y_m"].to_list()
    if len(xs) < k * every + 1:
        sys.exit(f"bench-vs-moordyn: the trace has {len(xs)} apex rows, expected {k * every + 1}")
    return [(xs[j * every], ys[j * every]) for j in range(k + 1)], t_max, taut_check(df)


def engine_cpu_ns(exe, tmp, duration_s):
    """Our CPU time per segment per step: a long and a short run of the case, differenced
    (the process start, scenario parse and model build cancel)."""
    _, _, long_cpu = airdrop(exe, tmp, "speed-long", duration_s)
    _, _, short_cpu = airdrop(exe, tmp, "speed-short", 0.01 * duration_s)
    steps = round(0.99 * duration_s / DT_S)
    return 1e9 * max(long_cpu - short_cpu, 0.0) / (steps * SEGMENTS)


def dist(a, b):
    return math.hypot(a[0] - b[0], a[1] - b[1])


def tolerance(base, stretched, slack_force_n, slack_until_s):
    """The bound on |ours - MoorDyn| at each sample, from the conventions that still differ.

    - Drag length: the engine puts a node's drag on its segments' current lengths, MoorDyn on
      their rest lengths, so at every node and instant the engine's line drag is MoorDyn's
      times l / l0, a factor in [1, 1 + eps_max] (eps_max: the largest strain, from the
      largest tension). The run `stretched` scales the line's drag by exactly 1 + eps_max, so
      |stretched - base| bounds the end mass's response to first order; twice that covers the
      second-order terms (the response is linear in a perturbation this small, eps_max ~ 2e-3).
    - Slack segments (see `taut_check`, only while the first front runs): a force of at most
      `slack_force_n` on a node of a segment's mass, from t = 0 to `slack_until_s`, moves it by
      at most F t^2 / (2 m); the end mass, heavier and further along, by less.
    - The rest, relative to the end mass's 10 m scale: buoyancy in MoorDyn's RHO_MD fluid
      (4e-10 of the line's weight), the airspeed of 1e-9 km/h the laid-out start gives every
      node (3e-10 m after 1 s), the bridle (under 2e-8 N against 20 N of weight), the
      air density (the same ISA formula at 0 m) and round-off: 1e-6 m covers them."""
    m_node = MU_KGPM * SEG_L0
    slack_m = slack_force_n / m_node * slack_until_s**2 / 2.0
    return [2.0 * dist(s, b) + slack_m + 1e-6 for b, s in zip(base, stretched)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--airdrop", default="target/release/airdrop")
    ap.add_argument("--min-ratio", type=float, default=None,
                    help="fail (exit 1) if MoorDyn's ns per segment-step over ours is below this")
    ap.add_argument("--engine-seconds", type=float, default=20.0,
                    help="simulated seconds of our timed run")
    ap.add_argument("--moordyn-seconds", type=float, default=2.0,
                    help="simulated seconds of MoorDyn's timed run")
    ap.add_argument("--repeats", type=int, default=3,
                    help="alternating timed runs of each code; the fastest of each counts")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    exe = os.path.abspath(a.airdrop)
    with tempfile.TemporaryDirectory(prefix="bench-vs-moordyn-") as tmp:
        # ---- Accuracy ----
        _, tr, _ = airdrop(exe, tmp, "accuracy", HORIZON_S, trace=True)
        ours, t_max, (n_slack, t_slack, slack_force) = engine_path(tr)
        strain_max = t_max / EA_N
        _, tr2, _ = airdrop(exe, tmp, "drag-stretched", HORIZON_S, trace=True,
                            drag_scale=1.0 + strain_max)
        stretched, _, _ = engine_path(tr2)
        md = moordyn_path(tmp)
        tol = tolerance(ours, stretched, slack_force, t_slack)
        errs = [dist(o, m) for o, m in zip(ours, md)]
        worst = max(range(len(errs)), key=lambda j: errs[j] / tol[j])
        taut = t_slack < 3.0 * FRONT_S
        accurate = all(e <= t for e, t in zip(errs, tol))
        # ---- Speed ----
        md_ns, our_ns = [], []
        for _ in range(a.repeats):
            md_ns.append(moordyn_cpu_ns(tmp, a.moordyn_seconds))
            our_ns.append(engine_cpu_ns(exe, tmp, a.engine_seconds))
    ratio = min(md_ns) / min(our_ns)
    result = {
        "moordyn_version": importlib.metadata.version("moordyn"),
        "case": f"{SEGMENTS} segments, RK4, dt {DT_S} s, taut pendulum released at "
                f"{90 + ANGLE_DEG:.0f} deg off the vertical",
        "moordyn_ns_per_segment_step": min(md_ns),
        "airdrop_ns_per_segment_step": min(our_ns),
        "ratio": ratio,
        "moordyn_ns_all": md_ns,
        "airdrop_ns_all": our_ns,
        "end_mass_final_m": {"airdrop": ours[-1], "moordyn": md[-1]},
        "max_deviation_m": max(errs),
        "worst_deviation_over_tolerance": errs[worst] / tol[worst],
        "worst_at_s": worst * SAMPLE_S,
        "tolerance_at_worst_m": tol[worst],
        "max_tolerance_m": max(tol),
        "strain_max": strain_max,
        "slack_rows": n_slack,
        "slack_until_s": t_slack,
        "slack_force_bound_n": slack_force,
        "taut": taut,
        "tension_max_n": t_max,
        "accurate": accurate,
    }
    if a.json:
        print(json.dumps(result))
    else:
        print(f"case: {result['case']}")
        print(f"MoorDyn {importlib.metadata.version('moordyn'):7} : {min(md_ns):8.1f} ns per segment-step "
              f"(runs: {', '.join(f'{v:.1f}' for v in md_ns)})")
        print(f"airdrop         : {min(our_ns):8.1f} ns per segment-step "
              f"(runs: {', '.join(f'{v:.1f}' for v in our_ns)})")
        print(f"ratio           : {ratio:.2f}x (MoorDyn / airdrop)")
        print(f"accuracy        : end mass over {HORIZON_S} s, largest |airdrop - MoorDyn| "
              f"{max(errs):.3e} m; worst against its tolerance {errs[worst]:.3e} / "
              f"{tol[worst]:.3e} m at t = {worst * SAMPLE_S:.2f} s")
        print(f"taut            : strain up to {strain_max:.2e} (tension {t_max:.2f} N); "
              f"{n_slack} tensionless segment-steps, the last at t = {t_slack:.4f} s "
              f"(first front {FRONT_S:.4f} s), B |eps'| <= {slack_force:.1e} N there")
    ok = True
    if not taut:
        print(f"bench-vs-moordyn: a segment carries no tension at t = {t_slack:.4f} s, after "
              f"the first tension front ({FRONT_S:.4f} s): the case is not taut, the "
              "comparison does not hold", file=sys.stderr)
        ok = False
    if not accurate:
        print(f"bench-vs-moordyn: the end mass deviates from MoorDyn's by {errs[worst]:.3e} m "
              f"at t = {worst * SAMPLE_S:.2f} s, over its tolerance {tol[worst]:.3e} m",
              file=sys.stderr)
        ok = False
    if a.min_ratio is not None and not ratio >= a.min_ratio:
        print(f"bench-vs-moordyn: MoorDyn / airdrop = {ratio:.2f}, below the bound "
              f"{a.min_ratio}: a gross regression of the line model's speed", file=sys.stderr)
        ok = False
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
