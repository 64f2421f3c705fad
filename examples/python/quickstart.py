"""A first campaign from Python: run it, read it with polars, print an outcome's probability
by traction-ratio bin with its 95 % Wilson interval, and draw it if matplotlib is installed.

    pip install ./python polars            # from the repository root
    python examples/python/quickstart.py   # writes out/quickstart/ and quickstart.png
"""

import math
import pathlib
import tempfile

import polars as pl

import airdrop_mc as am

ROOT = pathlib.Path(__file__).resolve().parents[2]

# A small campaign: the default campaign's spreads over 400 random draws.
spec_text = (ROOT / "campaigns" / "heavy-cargo-dispersion.toml").read_text()
spec_text = spec_text.replace("runs = 3700", "runs = 400").replace(
    'sampler = "lhs"', 'sampler = "random"'
).replace('name = "heavy-cargo-dispersion"', 'name = "quickstart"').replace(
    'scenario = "heavy-cargo.toml"', f'scenario = "{ROOT / "campaigns" / "heavy-cargo.toml"}"'
)
spec = pathlib.Path(tempfile.mkdtemp()) / "quickstart.toml"
spec.write_text(spec_text)

report = am.run(spec, out="out/quickstart", resume=True)
print(report["summary_text"])

df = am.read("out/quickstart", polars=True)


def wilson(k: int, n: int, z: float = 1.96):
    centre = (k + z * z / 2) / (n + z * z)
    half = z * math.sqrt(k * (n - k) / n + z * z / 4) / (n + z * z)
    return max(0.0, centre - half), min(1.0, centre + half)


# Line sail is defined for the runs that reached line stretch (status ok); a payload that never
# left the aircraft (no_exit) is an outcome of its own, counted beside it, never as "no sail".
bins = (
    df.with_columns(k_bin=(pl.col("extraction_traction_ratio") * 5).floor() / 5)
    .group_by("k_bin")
    .agg(
        runs=pl.len(),
        no_exit=(pl.col("status") == "no_exit").sum(),
        ok=(pl.col("status") == "ok").sum(),
        sails=((pl.col("status") == "ok") & pl.col("line_sail")).sum(),
    )
    .sort("k_bin")
)
print("P(line sail) by traction ratio K, over the runs that reached line stretch:")
rows = []
for k_bin, runs, no_exit, ok, sails in bins.iter_rows():
    if ok == 0:
        print(f"  K in [{k_bin:.1f}, {k_bin + 0.2:.1f}): no run reached line stretch ({no_exit} no_exit)")
        continue
    low, high = wilson(sails, ok)
    rows.append((k_bin, sails / ok, low, high))
    print(f"  K in [{k_bin:.1f}, {k_bin + 0.2:.1f}): {sails:3d} / {ok:3d} = {sails / ok:.3f}  "
          f"95 % [{low:.3f}, {high:.3f}]   ({no_exit} of {runs} runs no_exit)")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no figure")
else:
    x = [r[0] + 0.1 for r in rows]
    p = [r[1] for r in rows]
    err = [[r[1] - r[2] for r in rows], [r[3] - r[1] for r in rows]]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.errorbar(x, p, yerr=err, fmt="o", capsize=4, clip_on=False)
    ax.set_xlabel("traction ratio K (bin centre)")
    ax.set_ylabel("P(line sail), 95 % Wilson interval")
    ax.set_ylim(0, 1)
    fig.tight_layout()
    fig.savefig("quickstart.png", dpi=120)
    print("wrote quickstart.png")
