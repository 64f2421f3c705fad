#!/usr/bin/env python3
"""Cross-check of the Sobol' indices of `airdrop sensitivity` with SALib.

Runs Saltelli campaigns of analytic scenarios with the engine (Ishigami with second-order
indices, the G-function without), reads their outputs in run_id order with DuckDB (the engine's
run order is SALib's sample order: A, AB_1..AB_d, [BA_1..BA_d], B per base point), gives them to
SALib's sobol.analyze and checks that its point estimates S1, ST and S2 equal the engine's to
1e-9 relative (both use Saltelli 2010 first order, Jansen total order, Saltelli 2002 second
order, outputs centred on their mean). The intervals differ by design (SALib: normal
approximation of the bootstrap spread; the engine: percentile bootstrap), so they are not
compared; the engine's intervals are checked against analytic values in its test suite.
Exit code 0 when everything agrees, 1 otherwise.

Usage: scripts/check_salib.py [--bin PATH] [--out DIR]
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys

import duckdb
import numpy as np
from SALib.analyze import sobol

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PI = math.pi


def fail(msg):
    print(f"SALib check FAILED: {msg}", file=sys.stderr)
    sys.exit(1)


def spec(name, function_toml, d, low, high, n, second_order):
    dispersion = "".join(
        f'"analytic.x.{i}" = {{ dist = "uniform", low = {low!r}, high = {high!r} }}\n'
        for i in range(d)
    )
    return (
        f'[campaign]\nname = "{name}"\nseed = 17\nsampler = "saltelli"\nbase_points = {n}\n'
        f"second_order = {'true' if second_order else 'false'}\n\n"
        f'[scenario]\nname = "{name}"\n[scenario.analytic]\n{function_toml}\n\n'
        f"[dispersion]\n{dispersion}"
    )


WORST = [0.0]


def close(a, b):
    WORST[0] = max(WORST[0], abs(a - b) / max(abs(b), 1e-300))
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


def check(args, name, function_toml, d, low, high, n, second_order):
    work = os.path.join(args.out, name)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    path = os.path.join(work, "spec.toml")
    with open(path, "w") as f:
        f.write(spec(name, function_toml, d, low, high, n, second_order))
    out = os.path.join(work, "out")
    subprocess.run([args.bin, "run", path, "--out", out, "--quiet"], check=True)
    res = subprocess.run(
        [args.bin, "sensitivity", out, "--json", "--sobol"],
        check=True,
        capture_output=True,
        text=True,
    )
    engine = json.loads(res.stdout)
    rows = {(r["input"], r["measure"]): r["value"] for r in engine["rows"] if r["output"] == "analytic_y"}
    y = np.array(
        duckdb.sql(f"SELECT analytic_y FROM '{out}/part-*.parquet' ORDER BY run_id").fetchnumpy()["analytic_y"],
        dtype=np.float64,
    )
    stride = 2 * d + 2 if second_order else d + 2
    if y.size != n * stride:
        fail(f"{name}: {y.size} outputs, expected {n * stride}")
    names = [f"analytic_x_{i}" for i in range(d)]
    problem = {"num_vars": d, "names": names, "bounds": [[low, high]] * d}
    si = sobol.analyze(problem, y, calc_second_order=second_order, num_resamples=10, seed=1)
    compared = 0
    for i, x in enumerate(names):
        for key, measure in (("S1", "sobol_first"), ("ST", "sobol_total")):
            ours, theirs = rows[(x, measure)], float(si[key][i])
            if not close(ours, theirs):
                fail(f"{name} {key} {x}: engine {ours!r} vs SALib {theirs!r}")
            compared += 1
    if second_order:
        for i in range(d):
            for j in range(i + 1, d):
                ours, theirs = rows[(f"{names[i]},{names[j]}", "sobol_second")], float(si["S2"][i][j])
                if not close(ours, theirs):
                    fail(f"{name} S2 {i},{j}: engine {ours!r} vs SALib {theirs!r}")
                compared += 1
    print(
        f"SALib check {name}: {compared} indices agree to 1e-9 relative "
        f"(largest relative difference {WORST[0]:.1e}; N = {n}, {y.size} runs)"
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "airdrop"))
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "salib-out"))
    args = ap.parse_args()
    check(args, "salib-ishigami", 'function = "ishigami"\nx = [0.0, 0.0, 0.0]', 3, -PI, PI, 1024, True)
    check(
        args,
        "salib-gfunction",
        'function = "g_function"\nx = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]\ncoefficients = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0]',
        6,
        0.0,
        1.0,
        512,
        False,
    )


if __name__ == "__main__":
    main()
