"""The Python package against the command line and independent readers.

The command line is the reference: `am.simulate` must return exactly its JSON, `am.run` must
write the rows `airdrop run` writes, and `am.read` must hold what DuckDB reads from the parts.
The binary is `AIRDROP_BIN`, else `target/release/airdrop` of this repository.
"""

import _thread
import sys
import json
import os
import pathlib
import subprocess
import threading

import duckdb
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import airdrop_mc as am

ROOT = pathlib.Path(__file__).resolve().parents[2]
CAMPAIGNS = ROOT / "campaigns"
BIN = os.environ.get("AIRDROP_BIN", str(ROOT / "target" / "release" / "airdrop"))


def cli(*args, check=True):
    return subprocess.run([BIN, *args], capture_output=True, text=True, check=check)


def cli_json(*args):
    return json.loads(cli("simulate", *args, "--json").stdout)


def small_spec(tmp_path, runs, name="py-small"):
    """The default campaign's spreads over `runs` runs (random sampler, so the rows of a
    resumed run are the rows of an uninterrupted one)."""
    text = (CAMPAIGNS / "heavy-cargo-dispersion.toml").read_text()
    lines = []
    for line in text.splitlines():
        key = line.split("=")[0].strip()
        if key == "runs":
            line = f"runs = {runs}"
        elif key == "name":
            line = f'name = "{name}"'
        elif key == "scenario":
            line = f'scenario = "{CAMPAIGNS / "heavy-cargo.toml"}"'
        elif key == "sampler":
            line = 'sampler = "random"'
        elif key == "rows_per_part":
            line = "rows_per_part = 16"
        lines.append(line)
    p = tmp_path / f"{name}.toml"
    p.write_text("\n".join(lines) + "\n")
    return p


SIM_CASES = [
    (None, {}, 0),
    (None, {"extraction.traction_ratio": 1.5}, 0),
    (None, {"extraction.traction_ratio": 0.1}, 0),  # no_exit: null phase-2 fields
    (
        None,
        {
            "extraction.traction_ratio": 0.6,
            "wind.gust_max_mps": 6,
            "wind.gust_band_top_m": 1200,
            "wind.random_max_mps": 0.8,
        },
        7,
    ),
    (CAMPAIGNS / "missile-line-sail.toml", {}, 0),
    (CAMPAIGNS / "missile-line-sail.toml", {"payload.angle_of_attack_deg": 5}, 3),
]


@pytest.mark.parametrize("scenario,sets,seed", SIM_CASES)
def test_simulate_equals_the_cli_json(scenario, sets, seed):
    args = [] if scenario is None else [str(scenario)]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    args += ["--seed", str(seed)]
    want = cli_json(*args)
    got = am.simulate(scenario, set=sets, seed=seed)
    assert got == want
    # Equal as floats is not enough: the same bits, so the same shortest repr.
    assert json.dumps(got, sort_keys=True) == json.dumps(want, sort_keys=True)


def test_simulate_trace_equals_the_cli_trace_file(tmp_path):
    f = tmp_path / "t.parquet"
    cli("simulate", "--set", "extraction.traction_ratio=1.5", "--trace", str(f), "--trace-every", "5")
    summary, trace = am.simulate(set={"extraction.traction_ratio": 1.5}, trace=True, trace_every=5)
    assert summary["status"] == "ok"
    want = pq.read_table(f)
    assert trace.column_names == want.column_names
    assert trace.equals(want)
    assert trace.schema.metadata[b"airdrop.seed"] == b"0"


def test_input_errors_name_path_value_and_rule_as_the_cli_does():
    with pytest.raises(am.InputError) as e:
        am.simulate(set={"bay.frictoin": 0.2})
    assert (e.value.path, e.value.value) == ("bay.frictoin", "0.2")
    assert "unknown path" in e.value.rule
    r = cli("simulate", "--set", "bay.frictoin=0.2", check=False)
    assert r.returncode == 2
    assert str(e.value) in r.stderr
    with pytest.raises(am.InputError) as e:
        am.simulate(set={"bay.friction": -1})
    assert e.value.path == "bay.friction"
    assert isinstance(e.value, ValueError)
    with pytest.raises(am.InputError):
        am.run(CAMPAIGNS / "no-such-campaign.toml", out="/nonexistent-never-written")


def sorted_duckdb(out):
    r = duckdb.sql(f"SELECT * FROM '{out}/*.parquet' ORDER BY run_id").arrow()
    # DuckDB 1.x returns a Table, 2.x a RecordBatchReader.
    return r.read_all() if isinstance(r, pa.RecordBatchReader) else r


def test_run_and_read_equal_the_cli_and_duckdb(tmp_path):
    spec = small_spec(tmp_path, 48)
    rep = am.run(spec, tmp_path / "py", threads=2, progress=False)
    assert rep["ran"] == 48 and rep["manifest"]["complete"]
    assert "runs: 48" in rep["summary_text"]
    cli("run", str(spec), "--out", str(tmp_path / "cli"), "--quiet")

    table = am.read(tmp_path / "py")
    assert table.num_rows == 48
    assert table.column("run_id").to_pylist() == list(range(48))
    # The engine's reader and DuckDB's agree cell by cell; the CLI's directory is the same.
    ddb = sorted_duckdb(tmp_path / "py")
    assert table.column_names == ddb.column_names
    for name in table.column_names:
        assert table.column(name).to_pylist() == ddb.column(name).to_pylist(), name
    assert am.read(tmp_path / "cli").equals(table)

    frame = am.read(tmp_path / "py", polars=True)
    assert isinstance(frame, pl.DataFrame)
    assert frame.equals(pl.from_arrow(table))

    md = am.metadata(tmp_path / "py")
    assert md["airdrop.spec_hash"] == rep["manifest"]["spec_hash"]
    assert md["airdrop.campaign_spec"] == spec.read_text()


def test_keyboard_interrupt_stops_cleanly_and_resume_finishes_identically(tmp_path):
    spec = small_spec(tmp_path, 400, name="py-interrupt")
    out = tmp_path / "int"
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt, match="resume=True"):
        am.run(spec, out, threads=1, progress=False)
    timer.cancel()
    partial = am.read(out)
    assert 0 < partial.num_rows < 400
    rep = am.run(spec, out, threads=2, resume=True, progress=False)
    assert rep["already_done"] == partial.num_rows
    assert rep["manifest"]["complete"]
    cli("run", str(spec), "--out", str(tmp_path / "whole"), "--quiet")
    assert am.read(out).equals(am.read(tmp_path / "whole"))


def test_read_refuses_a_directory_without_parts(tmp_path):
    with pytest.raises(am.InputError) as e:
        am.read(tmp_path)
    assert e.value.path == "out"


def test_help_is_useful():
    for f in (am.simulate, am.run, am.read, am.metadata):
        assert f.__doc__ and len(f.__doc__) > 100
    assert "KeyboardInterrupt" in am.run.__doc__


def test_quickstart_example_runs(tmp_path):
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "quickstart.py")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "P(line sail) by traction ratio K" in r.stdout
    assert am.read(tmp_path / "out" / "quickstart").num_rows == 400


def test_campaign_directory_is_a_dataset_for_every_reader(tmp_path):
    """With the manifest and the lock in the directory and the traces kept beside it, every
    dataset reader opening DIR (pyarrow, pandas, polars) or its parts' glob (DuckDB) sees the runs
    and nothing else. Where a filesystem has no unnamed files, a killed writer's hidden temporary
    file stays in DIR until --resume: pyarrow, pandas and DuckDB skip it, polars takes the parts'
    glob."""
    spec = small_spec(tmp_path, 40, name="py-dataset")
    spec.write_text(spec.read_text().replace("rows_per_part = 16", "rows_per_part = 16\nkeep_traces = true"))
    out = tmp_path / "ds"
    am.run(spec, out, progress=False)
    names = sorted(p.name for p in out.iterdir())
    assert any(n.startswith("_manifest-") for n in names), names
    assert any(n.startswith(".lock-") for n in names), names
    assert len(list((tmp_path / "ds.traces").glob("run-*.parquet"))) == 40

    want = am.read(out)
    assert want.num_rows == 40

    def same(table, who):
        table = table.sort_by("run_id")
        assert table.column_names == want.column_names, who
        for name in want.column_names:
            assert table.column(name).to_pylist() == want.column(name).to_pylist(), (who, name)

    import pandas as pd
    import pyarrow.dataset as ds

    def read_all(polars_source):
        same(ds.dataset(out, format="parquet").to_table(), "pyarrow.dataset")
        same(pq.read_table(out), "pyarrow.parquet.read_table")
        same(pl.read_parquet(polars_source).to_arrow(), "polars.read_parquet")
        same(pl.scan_parquet(polars_source).collect().to_arrow(), "polars.scan_parquet")
        same(pa.Table.from_pandas(pd.read_parquet(out), preserve_index=False), "pandas")
        r = duckdb.sql(f"SELECT * FROM '{out}/*.parquet'").arrow()
        same(r.read_all() if isinstance(r, pa.RecordBatchReader) else r, "duckdb")
        same(am.read(out), "am.read")

    read_all(out)
    (out / ".part-deadbeef-s1of1-0000000000.parquet.tmp-12345").write_bytes(b"half a file")
    read_all(f"{out}/part-*.parquet")


def test_inputs_and_outputs_are_told_apart_by_role(tmp_path):
    spec = small_spec(tmp_path, 8, name="py-roles")
    out = tmp_path / "roles"
    am.run(spec, out, progress=False)
    part = sorted(out.glob("part-*.parquet"))[0]
    schema = pq.read_schema(part)
    roles = {f.name: f.metadata[b"role"].decode() for f in schema}
    dispersed = [d["column"] for d in json.loads(am.metadata(out)["airdrop.dispersed"])]
    assert [n for n, r in roles.items() if r == "input"] == dispersed
    assert {n for n, r in roles.items() if r == "id"} == {"run_id", "seed"}
    # The outputs whose names start like inputs' are outputs.
    for name in ("line_stretch_time_s", "line_sail_index", "line_sail", "status"):
        assert roles[name] == "output", name
    assert not schema.field("run_id").nullable
    # The docs' DuckDB query for the inputs selects exactly them.
    con = duckdb.connect()
    con.sql(
        f"""SET VARIABLE inputs = (
          SELECT json_extract_string(decode(value), '$[*].column')
          FROM parquet_kv_metadata('{out}/*.parquet') WHERE decode(key) = 'airdrop.dispersed' LIMIT 1)"""
    )
    rel = con.sql(
        f"SELECT COLUMNS(lambda c: list_contains(getvariable('inputs'), c)) FROM '{out}/*.parquet'"
    )
    assert rel.columns == dispersed


def test_status_equals_the_cli_json_with_events(tmp_path):
    spec = CAMPAIGNS / "missile-line-sail-dispersion.toml"
    out = tmp_path / "ms"
    am.run(spec, out, runs=32, progress=False)
    got = am.status(out)
    want = json.loads(cli("status", str(out), "--json").stdout)
    assert got == want
    events = got["summary"]["events"]
    assert any("line_break" in json.dumps(e) for e in (events if isinstance(events, list) else [events]))


def test_runs_and_set_grow_a_campaign_like_the_cli(tmp_path):
    spec = small_spec(tmp_path, 400, name="py-grow")
    out = tmp_path / "grow"
    sets = {"wind.random_knot_spacing_s": 0.25}
    am.run(spec, out, runs=16, set=sets, progress=False)
    first = am.read(out)
    assert first.num_rows == 16
    rep = am.run(spec, out, runs=32, set=sets, resume=True, progress=False)
    assert rep["already_done"] == 16 and rep["manifest"]["complete"]
    grown = am.read(out)
    assert grown.slice(0, 16).equals(first)
    cli("run", str(spec), "--out", str(tmp_path / "cli"), "--runs", "32",
        "--set", "wind.random_knot_spacing_s=0.25", "--quiet")
    assert grown.equals(am.read(tmp_path / "cli"))
    assert "0.25" in am.metadata(out)["airdrop.overrides"]


def test_compare_equals_the_cli_json_and_refuses_what_does_not_pair(tmp_path):
    # Doubling the breaking force moves only tension_margin, by margin_A + 1 in every run.
    spec = small_spec(tmp_path, 16, name="py-compare")
    a, b = tmp_path / "a", tmp_path / "b"
    am.run(spec, a, progress=False)
    am.run(spec, b, set={"line.breaking_force_n": 9000}, progress=False)
    got = am.compare(a, b)
    assert got == json.loads(cli("compare", str(a), str(b), "--json").stdout)
    margins = am.read(a).column("tension_margin").drop_null().to_pylist()
    o = next(x for x in got["outputs"] if x["output"] == "tension_margin")
    assert o["n"] == len(margins)
    assert o["mean_difference"] == pytest.approx(sum(m + 1 for m in margins) / len(margins), rel=1e-12)
    assert got["status_sequence_changed"]["runs"] == 0
    other = tmp_path / "seed"
    text = spec.read_text().replace("seed = 20231905", "seed = 1")
    p = tmp_path / "py-compare-seed.toml"
    p.write_text(text)
    am.run(p, other, progress=False)
    with pytest.raises(am.InputError) as e:
        am.compare(a, other)
    assert "seed 20231905 against 1" in e.value.rule
def test_sensitivity_equals_the_cli_parquet_table(tmp_path):
    spec = tmp_path / "ishigami.toml"
    dispersion = "".join(
        f'"analytic.x.{i}" = {{ dist = "uniform", low = -3.141592653589793, high = 3.141592653589793 }}\n'
        for i in range(3)
    )
    spec.write_text(
        '[campaign]\nname = "py-sens"\nseed = 2\nsampler = "saltelli"\nbase_points = 128\n\n'
        '[scenario]\nname = "ishigami"\n[scenario.analytic]\nfunction = "ishigami"\nx = [0.0, 0.0, 0.0]\n\n'
        f"[dispersion]\n{dispersion}"
    )
    out = tmp_path / "sens"
    am.run(spec, out, progress=False)
    got = am.sensitivity(out, event="analytic_y < 0")
    table = tmp_path / "sens.parquet"
    cli("sensitivity", str(out), "--event", "analytic_y < 0", "--out", str(table))
    want = pq.read_table(table)
    assert got.column_names == ["input", "output", "measure", "value", "low", "high", "n", "excluded", "note"]
    assert got.to_pylist() == want.to_pylist()
    measures = set(got.column("measure").to_pylist())
    assert {"spearman", "prcc", "srrc", "sobol_first", "sobol_total", "ks_distance"} <= measures
    only = am.sensitivity(out, outputs=["analytic_y"])
    assert set(only.column("output").to_pylist()) == {"analytic_y"}
    with pytest.raises(am.InputError):
        am.sensitivity(out, outputs=["no_such_column"])
