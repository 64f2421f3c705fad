#!/usr/bin/env python3
"""Interop check of campaign output with real clients (DuckDB, polars, pyarrow, pandas).

A campaign directory is read as DIR by pyarrow.dataset, pyarrow.parquet, pandas and polars
(read_parquet and scan_parquet), and as DIR/*.parquet by DuckDB, each seeing exactly the runs.

Runs a small campaign with the engine, then checks that
  SELECT count(*), avg(line_sail::INT) FROM 'DIR/*.parquet'
in DuckDB and the same in polars agree with the engine's own summary (its manifest), that
the column types are the natural ones: integers, doubles, booleans, strings, lists of doubles
(no strings for numbers), that DuckDB evaluates every [events] expression to the engine's
event column, and that the exact percentiles of `airdrop status --json` equal polars'. Exit code 0 when everything agrees, 1 otherwise.

Usage: scripts/check_interop.py [--bin PATH] [--campaign FILE] [--out DIR]
"""

import argparse
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import tomllib

import duckdb
import polars as pl

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fail(msg):
    print(f"interop check FAILED: {msg}", file=sys.stderr)
    sys.exit(1)


def expected_type(name, dispersed):
    """The natural type of each column, from the schema in docs/campaigns.md."""
    ints = {"run_id": "BIGINT", "seed": "UBIGINT"}
    strings = {"status", "error", "status_sequence", "danger_point"}
    if name in ints:
        return ints[name]
    if name in strings:
        return "VARCHAR"
    if name == "line_sail" or name.startswith("event_"):
        return "BOOLEAN"
    if name in ("status_change_times_s", "pitch_history_deg"):
        return "DOUBLE[]"
    return "DOUBLE"  # dispersed inputs and every other summary field


def same(a, b):
    if a is None or b is None:
        return a is None and b is None
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)


def manifest(out):
    """The one manifest of a campaign directory: the JSON in the footer of its zero-row Parquet
    file `_manifest-*.parquet`."""
    manifests = glob.glob(os.path.join(out, "_manifest-*.parquet"))
    if len(manifests) != 1:
        fail(f"expected one manifest, found {manifests}")
    kv = duckdb.connect().execute(
        f"SELECT decode(key), decode(value) FROM parquet_kv_metadata('{manifests[0]}')").fetchall()
    return json.loads(dict(kv)["airdrop.manifest"])


def check_dataset_readers(bin_path, out):
    """A campaign directory (without kept traces) is a dataset every reader opens as DIR:
    pyarrow.dataset, pyarrow.parquet, pandas, polars (read and scan) and DuckDB's glob, each
    seeing exactly the runs, though the manifest and the lock are there too."""
    import pandas as pd
    import pyarrow.dataset as ds
    import pyarrow.parquet as pq

    shutil.rmtree(out, ignore_errors=True)
    r = subprocess.run([bin_path, "run", "--runs", "40", "--out", out, "--quiet"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"engine exited {r.returncode}: {r.stderr}")
    names = sorted(os.listdir(out))
    if not any(n.startswith("_manifest-") for n in names) or not any(n.startswith(".lock-") for n in names):
        fail(f"expected a manifest and a lock file in {names}")
    want = manifest(out)["rows"]
    readers = {
        "pyarrow.dataset": lambda: ds.dataset(out, format="parquet").to_table().num_rows,
        "pyarrow.parquet.read_table": lambda: pq.read_table(out).num_rows,
        "pandas.read_parquet": lambda: len(pd.read_parquet(out)),
        "polars.read_parquet": lambda: pl.read_parquet(out).height,
        "polars.scan_parquet": lambda: pl.scan_parquet(out).select(pl.len()).collect().item(),
        "duckdb DIR/*.parquet": lambda: duckdb.connect().execute(
            f"SELECT count(*) FROM '{out}/*.parquet'").fetchone()[0],
    }
    for who, count in readers.items():
        try:
            n = count()
        except Exception as e:  # noqa: BLE001 (report any client error)
            fail(f"{who} cannot read the campaign directory {out}: {e}")
        if n != want:
            fail(f"{who} reads {n} rows of {out}, the engine wrote {want}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "airdrop"))
    ap.add_argument("--campaign", default=os.path.join(ROOT, "campaigns", "traction-sweep.toml"))
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "interop-out"))
    args = ap.parse_args()
    check_dataset_readers(args.bin, args.out + "-dataset")

    shutil.rmtree(args.out, ignore_errors=True)
    r = subprocess.run([args.bin, "run", args.campaign, "--out", args.out, "--quiet"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"engine exited {r.returncode}: {r.stderr}")
    m = manifest(args.out)
    if not m["complete"]:
        fail("the campaign is not complete")
    engine_count = m["rows"]
    ls = m["line_sail"]
    engine_avg = ls["hits"] / ls["known"] if ls["known"] else None
    pattern = os.path.join(args.out, "*.parquet")

    con = duckdb.connect()
    count, avg = con.execute(
        f"SELECT count(*), avg(line_sail::INT) FROM '{pattern}'").fetchone()
    if count != engine_count or not same(avg, engine_avg):
        fail(f"DuckDB count/avg {count}/{avg} vs engine {engine_count}/{engine_avg}")

    df = pl.read_parquet(pattern)
    pl_count = df.height
    pl_avg = df.select(pl.col("line_sail").cast(pl.Int32).mean()).item()
    if pl_count != engine_count or not same(pl_avg, engine_avg):
        fail(f"polars count/avg {pl_count}/{pl_avg} vs engine {engine_count}/{engine_avg}")

    # Status counts agree too.
    duck_status = dict(con.execute(
        f"SELECT status, count(*) FROM '{pattern}' GROUP BY status").fetchall())
    if duck_status != m["status_counts"]:
        fail(f"status counts: DuckDB {duck_status} vs engine {m['status_counts']}")

    # Column types.
    described = con.execute(f"DESCRIBE SELECT * FROM '{pattern}'").fetchall()
    dispersed = set(p.replace(".", "_") for p in m["dispersed"])
    for name, ty, *_ in described:
        want = expected_type(name, dispersed)
        if ty != want:
            fail(f"DuckDB column {name} is {ty}, expected {want}")
    pl_want = {"BIGINT": pl.Int64, "UBIGINT": pl.UInt64, "VARCHAR": pl.String,
               "BOOLEAN": pl.Boolean, "DOUBLE": pl.Float64, "DOUBLE[]": pl.List(pl.Float64)}
    for name, dtype in df.schema.items():
        want = pl_want[expected_type(name, dispersed)]
        if dtype != want:
            fail(f"polars column {name} is {dtype}, expected {want}")
    # Unique run_ids 0..runs-1.
    ids = con.execute(f"SELECT min(run_id), max(run_id), count(DISTINCT run_id) FROM '{pattern}'").fetchone()
    if ids != (0, m["runs"] - 1, m["runs"]):
        fail(f"run_ids {ids} for {m['runs']} runs")
    # The worked queries of docs/campaigns.md run on this output.
    with open(os.path.join(ROOT, "docs", "campaigns.md")) as f:
        doc = f.read()
    queries = [block.split("```", 1)[0] for block in doc.split("```sql\n")[1:]]
    if len(queries) != 3:
        fail(f"expected three worked queries in docs/campaigns.md, found {len(queries)}")
    for q in queries:
        try:
            con.execute(q.replace("'DIR/*.parquet'", f"'{pattern}'")).fetchall()
        except Exception as e:  # noqa: BLE001 (report any client error)
            fail(f"worked query failed: {e}\n{q}")

    # File metadata: the spec hash and schema version are readable by a client.
    first = sorted(glob.glob(pattern))[0]
    kv = {k.decode() if isinstance(k, bytes) else k: v.decode() if isinstance(v, bytes) else v
          for _, k, v in con.execute(f"SELECT * FROM parquet_kv_metadata('{first}')").fetchall()}
    if kv.get("airdrop.spec_hash") != m["spec_hash"] or kv.get("airdrop.schema_version") != "1":
        fail(f"file metadata of {first}: {sorted(kv)}")

    # Events: DuckDB evaluates each expression of the recorded spec (the expression language is
    # SQL's, three-valued logic included) to the engine's event_<name> column, row by row.
    events = tomllib.loads(kv["airdrop.campaign_spec"]).get("events", {})
    if not events:
        fail("the interop campaign declares no [events]")
    for name, expr in events.items():
        bad = con.execute(
            f"SELECT count(*) FROM '{pattern}' WHERE (event_{name}) IS DISTINCT FROM ({expr})"
        ).fetchone()[0]
        if bad:
            fail(f"event {name} = {expr!r}: {bad} rows differ from DuckDB's evaluation")
        hits, known = con.execute(
            f"SELECT count(*) FILTER (WHERE event_{name}), count(event_{name}) FROM '{pattern}'"
        ).fetchone()
        e = m["events"][f"event_{name}"]
        if (hits, known) != (e["hits"], e["known"]):
            fail(f"event {name}: DuckDB {hits}/{known} vs manifest {e}")

    # `airdrop status --json`: exact percentiles equal polars' quantile with 'lower'
    # interpolation (the order statistic of rank floor(q (n - 1))), bit for bit.
    r = subprocess.run([args.bin, "status", args.out, "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"status --json exited {r.returncode}: {r.stderr}")
    summary = json.loads(r.stdout)["summary"]
    pct = summary["percentiles"]
    checked = 0
    for field, p in pct["fields"].items():
        col = df.select(pl.col(field).filter(pl.col(field).is_not_null() & pl.col(field).is_finite()))
        if p["n"] != col.height:
            fail(f"percentiles of {field}: n {p['n']} vs polars {col.height}")
        for q, v in zip(pct["q"], p["values"]):
            want = col.select(pl.col(field).quantile(q, interpolation="lower")).item()
            if v != want:
                fail(f"{field} q{q}: engine {v} vs polars {want}")
            checked += 1
    if checked == 0:
        fail("no percentile checked")
    for name in events:
        if summary["events"][f"event_{name}"]["hits"] != m["events"][f"event_{name}"]["hits"]:
            fail(f"status --json and the manifest disagree on event {name}")


if __name__ == "__main__":
    main()
    print("interop check ok: pyarrow, pandas, polars and DuckDB read the campaign directory; DuckDB and polars agree with the engine's summary, events and exact "
          "percentiles; column types are natural")
