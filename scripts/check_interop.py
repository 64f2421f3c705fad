#!/usr/bin/env python3
"""Interop check of campaign output with real clients (DuckDB, polars, pyarrow, pandas).

A campaign directory is read as DIR by pyarrow.dataset, pyarrow.parquet, pandas and polars
(read_parquet and scan_parquet), and as DIR/*.parquet by DuckDB, each seeing exactly the runs,
in every state a user meets: complete, with kept traces (beside it, in DIR.traces/), killed
mid-write at several moments, and after `airdrop merge` (the merged file's directory too). A
file pyarrow rewrote with its default snappy codec is read by `airdrop status` as the same rows.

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
import signal
import subprocess
import sys
import time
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


def read_counts(out):
    """The rows each dataset reader finds in `out` opened whole (DuckDB: `out/*.parquet`)."""
    import pandas as pd
    import pyarrow.dataset as ds
    import pyarrow.parquet as pq

    readers = {
        "pyarrow.dataset": lambda: ds.dataset(out, format="parquet").to_table().num_rows,
        "pyarrow.parquet.read_table": lambda: pq.read_table(out).num_rows,
        "pandas.read_parquet": lambda: len(pd.read_parquet(out)),
        "polars.read_parquet": lambda: pl.read_parquet(out).height,
        "polars.scan_parquet": lambda: pl.scan_parquet(out).select(pl.len()).collect().item(),
        "duckdb DIR/*.parquet": lambda: duckdb.connect().execute(
            f"SELECT count(*) FROM '{out}/*.parquet'").fetchone()[0],
    }
    counts = {}
    for who, count in readers.items():
        try:
            counts[who] = count()
        except Exception as e:  # noqa: BLE001 (report any client error)
            fail(f"{who} cannot read the directory {out}: {e}")
    return counts


def check_readers(out, want, state):
    """Every dataset reader opens `out` whole and sees exactly `want` rows."""
    for who, n in read_counts(out).items():
        if n != want:
            fail(f"{who} reads {n} rows of {out} ({state}), the engine wrote {want}")


def engine(bin_path, *args, ok=(0,)):
    r = subprocess.run([bin_path, *args], capture_output=True, text=True)
    if r.returncode not in ok:
        fail(f"airdrop {' '.join(args)} exited {r.returncode}: {r.stderr}")
    return r.stdout


def status_json(bin_path, path):
    """`airdrop status --json` (exit 1: an incomplete campaign, still summarised)."""
    return json.loads(engine(bin_path, "status", path, "--json", ok=(0, 1)))


def check_dataset_readers(bin_path, out):
    """A campaign directory is a dataset every reader opens as DIR: pyarrow.dataset,
    pyarrow.parquet, pandas, polars (read and scan) and DuckDB's glob, each seeing exactly the
    runs, though the manifest and the lock are there too."""
    shutil.rmtree(out, ignore_errors=True)
    engine(bin_path, "run", "--runs", "40", "--out", out, "--quiet")
    names = sorted(os.listdir(out))
    if not any(n.startswith("_manifest-") for n in names) or not any(n.startswith(".lock-") for n in names):
        fail(f"expected a manifest and a lock file in {names}")
    check_readers(out, manifest(out)["rows"], "complete")


def check_killed_writer(bin_path, out):
    """A campaign killed (SIGKILL) while its workers run and its writer writes parts, at several
    moments, is still a dataset every reader opens whole: nothing half-written, and no temporary
    file, is ever in DIR (parts are written unnamed and linked in complete). Each reader sees
    the rows of the parts, as many as `airdrop status` counts."""
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    spec = os.path.join(out + "-spec.toml")
    with open(spec, "w") as f:
        f.write(f"""[campaign]
name = "interop-killed"
runs = 1000000
seed = 7
sampler = "random"
scenario = "{os.path.join(ROOT, 'campaigns', 'heavy-cargo.toml')}"

[output]
rows_per_part = 4

[dispersion]
"extraction.traction_ratio" = {{ dist = "uniform", low = 0.3, high = 2.0 }}
""")
    for i, delay in enumerate([0.7, 0.45, 0.9, 0.6]):
        args = [bin_path, "run", spec, "--out", out, "--quiet"] + (["--resume"] if i else [])
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        time.sleep(delay)
        if p.poll() is not None:
            fail(f"the campaign to kill ended by itself: {p.stderr.read().decode()}")
        p.send_signal(signal.SIGKILL)
        p.wait()
        odd = [n for n in os.listdir(out) if not (n.endswith(".parquet") or n.startswith(".lock-"))]
        if odd:
            fail(f"a killed writer left {odd} in {out}")
        rows = status_json(bin_path, out)["rows"]
        if rows == 0:
            fail(f"no part written in {delay} s before the kill")
        check_readers(out, rows, f"killed after {delay} s")
    os.remove(spec)


def check_traces_and_merge(bin_path, out, rows):
    """Kept traces live beside the campaign directory (DIR.traces/), so DIR stays a dataset;
    after `airdrop merge` DIR is unchanged and the merged file, alone in a directory, is one too.
    A merged file rewritten by pyarrow with its default codec (snappy) is read by `airdrop
    status` as the same rows (content hash)."""
    import pyarrow.parquet as pq

    traces = out + ".traces"
    kept = [n for n in os.listdir(traces) if n.startswith("run-") and n.endswith(".parquet")]
    if len(kept) != rows:
        fail(f"{traces} holds {len(kept)} traces for {rows} runs")
    check_readers(out, rows, "traces kept")
    merged_dir = out + "-merged"
    shutil.rmtree(merged_dir, ignore_errors=True)
    os.makedirs(merged_dir)
    merged = os.path.join(merged_dir, "merged.parquet")
    engine(bin_path, "merge", out, "--out", merged)
    check_readers(out, rows, "merged")
    check_readers(merged_dir, rows, "the merged file's directory")
    snappy = os.path.join(merged_dir, "snappy", "merged-snappy.parquet")
    os.makedirs(os.path.dirname(snappy))
    pq.write_table(pq.read_table(merged), snappy)
    codec = pq.ParquetFile(snappy).metadata.row_group(0).column(0).compression
    if codec != "SNAPPY":
        fail(f"pyarrow wrote {codec}, not its default snappy")
    want = status_json(bin_path, out)
    got = status_json(bin_path, snappy)
    if (got["rows"], got["content_sha256"]) != (want["rows"], want["content_sha256"]):
        fail(f"airdrop status of pyarrow's snappy file: {got['rows']} rows, content "
             f"{got['content_sha256']}; the campaign's: {want['rows']}, {want['content_sha256']}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "airdrop"))
    ap.add_argument("--campaign", default=os.path.join(ROOT, "campaigns", "traction-sweep.toml"))
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "interop-out"))
    args = ap.parse_args()
    check_dataset_readers(args.bin, args.out + "-dataset")
    check_killed_writer(args.bin, args.out + "-killed")

    shutil.rmtree(args.out, ignore_errors=True)
    r = subprocess.run([args.bin, "run", args.campaign, "--out", args.out, "--quiet"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"engine exited {r.returncode}: {r.stderr}")
    m = manifest(args.out)
    if not m["complete"]:
        fail("the campaign is not complete")
    engine_count = m["rows"]
    check_traces_and_merge(args.bin, args.out, engine_count)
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
    print("interop check ok: pyarrow, pandas, polars and DuckDB read the campaign directory (complete, traces kept, killed, merged); airdrop reads pyarrow's snappy; DuckDB and polars agree with the engine's summary, events and exact "
          "percentiles; column types are natural")
