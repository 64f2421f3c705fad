#!/usr/bin/env python3
"""Subset simulation of the engine against OpenTURNS' SubsetSampling on the same limit states.

For each case (the linear limit state g = beta - sum(x) / sqrt(d) in 2 and 10 dimensions at
beta = 3, 4 and 4.75, and the four-branch series system with k = 7), runs a `sampler = "subset"`
campaign over the analytic scenario with the engine, and OpenTURNS' SubsetSampling with the same
N per level, p0 and proposal width on the same function. The two estimates must agree within
their 95 % intervals: the intervals overlap (the engine's lognormal interval, OpenTURNS'
p +- 1.96 p cov). Prints both,
with the exact probability (Phi(-beta); the four-branch value by quadrature). Exit code 0 when
every case agrees, 1 otherwise.

Usage: scripts/check_rare_openturns.py [--bin PATH] [--out DIR]
"""

import argparse
import glob
import json
import math
import os
import shutil
import subprocess
import sys

import openturns as ot
import pyarrow.parquet as pq

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
N = 1000
P0 = 0.1
WIDTH = 2.0 * math.sqrt(3.0)  # the engine's default proposal width
Z95 = 1.959963984540054


def phi_upper(x):
    return 0.5 * math.erfc(x / math.sqrt(2.0))


def four_branch_reference(k):
    """P = 2 Phi(-k/2) + int_{-k/2}^{k/2} phi(b) 2 Phi(-(3 + 0.2 b^2)) db (Simpson)."""
    n, lo, hi = 4000, -k / 2.0, k / 2.0
    h = (hi - lo) / n
    f = lambda b: math.exp(-0.5 * b * b) / math.sqrt(2 * math.pi) * 2 * phi_upper(3 + 0.2 * b * b)
    s = f(lo) + f(hi) + sum(f(lo + i * h) * (4 if i % 2 else 2) for i in range(1, n))
    return 2 * phi_upper(k / 2.0) + s * h / 3.0


def cases():
    for d in (2, 10):
        for beta in (3.0, 4.0, 4.75):
            xs = [f"x{i}" for i in range(d)]
            formula = f"{beta} - ({' + '.join(xs)}) / sqrt({d})"
            analytic = f'function = "limit_linear"\nbeta = {beta}\nx = {[0.0] * d}'
            yield f"linear d={d} beta={beta}", d, xs, formula, analytic, phi_upper(beta)
    k = 7.0
    s = "0.7071067811865476"
    q = "0.1 * (x0 - x1)^2"
    formula = (
        f"min(min(3 + {q} - (x0 + x1) * {s}, 3 + {q} + (x0 + x1) * {s}),"
        f" min((x0 - x1) + {k} * {s}, (x1 - x0) + {k} * {s}))"
    )
    yield "four-branch k=7", 2, ["x0", "x1"], formula, f'function = "four_branch"\nk = {k}\nx = [0.0, 0.0]', four_branch_reference(k)


def engine(bin_, out, name, d, analytic, seed):
    disp = "".join(
        f'"analytic.x.{i}" = {{ dist = "normal", mean = 0.0, sigma = 1.0 }}\n' for i in range(d)
    )
    spec = (
        f'[campaign]\nname = "{name}"\nseed = {seed}\nsampler = "subset"\n\n'
        f'[subset]\nlimit = "analytic_y < 0"\nruns_per_level = {N}\np0 = {P0}\nmax_levels = 20\n\n'
        f'[scenario]\nname = "{name}"\n[scenario.analytic]\n{analytic}\n\n[dispersion]\n{disp}'
    )
    d_ = os.path.join(out, name)
    shutil.rmtree(d_, ignore_errors=True)
    os.makedirs(d_)
    path = os.path.join(d_, "spec.toml")
    with open(path, "w") as f:
        f.write(spec)
    subprocess.run([bin_, "run", path, "--out", os.path.join(d_, "out"), "--quiet"], check=True)
    # The manifest is a zero-row Parquet file; its JSON is in the footer key airdrop.manifest.
    (manifest,) = glob.glob(os.path.join(d_, "out", "_manifest-part-*.parquet"))
    r = json.loads(pq.read_metadata(manifest).metadata[b"airdrop.manifest"])["rare"]["outcome"]
    e = r["estimate"]
    return e["probability"], e["cov"], tuple(e["interval"]), r["runs"]


def openturns(d, xs, formula, seed):
    ot.RandomGenerator.SetSeed(seed)
    g = ot.SymbolicFunction(xs, [formula])
    x = ot.RandomVector(ot.Normal(d))
    event = ot.ThresholdEvent(ot.CompositeRandomVector(g, x), ot.Less(), 0.0)
    algo = ot.SubsetSampling(event, WIDTH, P0)
    algo.setMaximumOuterSampling(N)
    algo.setBlockSize(1)
    algo.run()
    r = algo.getResult()
    return r.getProbabilityEstimate(), r.getCoefficientOfVariation()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "airdrop"))
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "rare-openturns"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    bad = 0
    print(f"subset simulation, N = {N} per level, p0 = {P0}; engine vs OpenTURNS {ot.__version__}")
    for i, (name, d, xs, formula, analytic, truth) in enumerate(cases()):
        slug = name.replace(" ", "-").replace("=", "")
        p1, c1, (lo1, hi1), n1 = engine(a.bin, a.out, slug, d, analytic, 100 + i)
        p2, c2 = openturns(d, xs, formula, 100 + i)
        lo2, hi2 = max(0.0, p2 * (1 - Z95 * c2)), p2 * (1 + Z95 * c2)
        ok = lo1 <= hi2 and lo2 <= hi1
        bad += not ok
        print(
            f"  {name:22s} exact {truth:.4e} | engine {p1:.4e} [{lo1:.3e}, {hi1:.3e}] CoV {c1:.3f}, {n1} runs"
            f" | OpenTURNS {p2:.4e} [{lo2:.3e}, {hi2:.3e}] CoV {c2:.3f}: {'ok' if ok else 'DISAGREE'}"
        )
    if bad:
        print(f"rare-event check FAILED: {bad} cases disagree", file=sys.stderr)
        sys.exit(1)
    print("rare-event check: every case agrees (the 95 % intervals overlap)")


if __name__ == "__main__":
    main()
