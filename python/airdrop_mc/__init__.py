"""airdrop-mc from Python: Monte Carlo dispersion campaigns of cargo airdrops.

One run simulates the payload's extraction from the cargo bay, then the straightening of the
parachute line; a campaign draws many seeded runs from distributions and writes one Parquet row
per run. This package calls the same engine as the ``airdrop`` command line: a summary from
:func:`simulate` holds exactly the values of ``airdrop simulate --json``, and :func:`run` writes
the same directory as ``airdrop run``.

    >>> import airdrop_mc as am
    >>> s = am.simulate(set={"extraction.traction_ratio": 1.5})
    >>> s["status"], s["peak_line_tension_n"]
    >>> am.run("campaigns/missile-line-sail-dispersion.toml", "out/missile")
    >>> df = am.read("out/missile", polars=True)

Bad input raises :class:`InputError` (a ValueError) naming the field (``path``), the value
(``value``) and the rule (``rule``), before anything runs or is written.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Mapping, Optional, Union

from . import _native
from ._native import InputError

__all__ = [
    "InputError",
    "simulate",
    "run",
    "status",
    "compare",
    "sensitivity",
    "read",
    "metadata",
    "__version__",
]

__version__: str = _native.engine_version()

PathLike = Union[str, "os.PathLike[str]"]


def _set_args(values: Optional[Mapping[str, Any]]) -> list:
    if values is None:
        return []
    out = []
    for path, value in values.items():
        if isinstance(value, bool):
            value = "true" if value else "false"
        out.append(f"{path}={value}")
    return out


def simulate(
    scenario: Optional[PathLike] = None,
    set: Optional[Mapping[str, Any]] = None,  # noqa: A002 - the command line's --set
    seed: int = 0,
    trace: bool = False,
    trace_every: int = 1,
):
    """Simulate one run (extraction, then line straightening) and return its summary.

    Args:
        scenario: a scenario TOML file; None for the built-in heavy-cargo scenario.
        set: overrides by dotted path, applied in order, as ``--set PATH=VALUE``:
            ``{"extraction.traction_ratio": 1.5, "bay.friction": 0.2}``.
        seed: the run seed (the random wind).
        trace: also return the time history of both phases.
        trace_every: with ``trace``, keep every N-th step (events are always kept).

    Returns:
        The summary as a dict, the keys and values of ``airdrop simulate --json``
        (``status``, ``departure_time_s``, ``peak_line_tension_n``, ...). With ``trace=True``,
        a pair ``(summary, trace)``, the trace a ``pyarrow.Table`` with the columns of
        ``airdrop simulate --trace`` (phase 1 rows: the payload's CG in the bay frame;
        phase 2 rows: line nodes in the ground frame).

    Raises:
        InputError: an unknown path, a value of the wrong type or outside its rule.
    """
    text, batch = _native.simulate(
        None if scenario is None else os.fspath(scenario),
        _set_args(set),
        seed,
        trace,
        trace_every,
    )
    summary = json.loads(text)
    if not trace:
        return summary
    import pyarrow as pa

    return summary, pa.Table.from_batches([batch])


def run(
    spec: Optional[PathLike] = None,
    out: Optional[PathLike] = None,
    threads: Optional[int] = None,
    runs: Optional[int] = None,
    set: Optional[Mapping[str, Any]] = None,  # noqa: A002 - the command line's --set
    resume: bool = False,
    progress: bool = True,
    dry_run: bool = False,
) -> Dict[str, Any]:
    """Run (or resume) a campaign into a directory of Parquet parts, as ``airdrop run``.

    The GIL is released while the runs go on every core. Ctrl-C (KeyboardInterrupt) stops
    starting runs, writes the ones in flight and raises; ``run(..., resume=True)`` then
    finishes the campaign, with rows identical to an uninterrupted one.

    Args:
        spec: a campaign TOML file; None for the built-in heavy-cargo dispersion.
        out: the output directory (default: the campaign's ``[output] dir``, else
            ``out/<campaign name>``).
        threads: worker threads (default: all cores).
        runs: the number of runs, replacing ``campaign.runs`` (``--runs N``). A random or Sobol
            campaign grows with ``resume=True, runs=M``: its first runs stay as they are.
        set: base-scenario values for every run by dotted path (``--set PATH=VALUE``),
            recorded in the file metadata.
        resume: continue a campaign in ``out``: run the run_ids no part holds yet.
        progress: draw the progress bar on stderr (when it is a terminal).
        dry_run: write only the sampled inputs; run nothing.

    Returns:
        The report: ``dir``, ``ran`` (runs evaluated by this call), ``already_done``,
        ``was_complete``, ``elapsed_s``, ``warnings``, ``summary_text`` (the end summary the
        command line prints) and ``manifest`` (counts by status, parts, spec hash, ...).

    Raises:
        InputError: a bad campaign file or a directory that holds another campaign.
        OSError: the directory cannot be written (the parts written so far stay valid).
        KeyboardInterrupt: Ctrl-C; resume with ``resume=True``.
    """
    text = _native.run(
        None if spec is None else os.fspath(spec),
        None if out is None else os.fspath(out),
        threads,
        runs,
        _set_args(set),
        resume,
        progress,
        dry_run,
    )
    return json.loads(text)


def status(out: PathLike) -> Dict[str, Any]:
    """The state and end summary of a campaign directory, as ``airdrop status DIR --json``.

    Returns:
        A dict: ``complete``, ``rows``, ``runs``, ``missing_run_ids``, ``failed`` (runs the
        engine could not carry out: status ``failed`` or ``diverged``), ``content_sha256``,
        and ``summary``: counts by status, every event of the campaign's ``[events]`` with its
        probability, Wilson and Clopper-Pearson 95 % intervals (and, for an event never seen,
        the one-sided bound and the runs a zero-failure demonstration needs), exact
        percentiles of every numeric output, and the adaptive-stopping state.
    """
    return json.loads(_native.status(os.fspath(out)))


def compare(dir_a: PathLike, dir_b: PathLike) -> Dict[str, Any]:
    """The paired comparison of two campaigns, as ``airdrop compare DIR_A DIR_B --json``.

    The campaigns pair when they have the same sampler, seed and run_ids and their runs the
    same seeds and shared inputs (common random numbers: random and LHS draws are keyed by
    input path, so adding, removing or editing other entries, or a ``set=`` on the base
    scenario, keeps them). Differences are B - A.

    Returns:
        A dict: ``runs``, ``sampler``, ``seed``, ``shared_inputs``, ``inputs_only_in_a``,
        ``inputs_only_in_b``, ``status_sequence_changed`` and ``status_changed`` (``runs``,
        ``share`` and its 95 % Wilson ``low``, ``high``), ``status_transitions``, and
        ``outputs``: per output ``n`` (runs where both define it), ``defined_in_a_only``,
        ``defined_in_b_only``, ``mean_a``, ``mean_b``, ``mean_difference``, ``sd_difference``
        and the 95 % paired-t interval ``low``, ``high``.

    Raises:
        InputError: the campaigns do not pair (the rule says why), or a directory is not a
            complete campaign.
    """
    return json.loads(_native.compare(os.fspath(dir_a), os.fspath(dir_b)))
SENSITIVITY_COLUMNS = ("input", "output", "measure", "value", "low", "high", "n", "excluded", "note")


def sensitivity(out: PathLike, outputs: Optional[list] = None, event: Optional[str] = None):
    """Which inputs drive each output, as ``airdrop sensitivity DIR --json`` (docs/sensitivity.md).

    Args:
        out: the campaign directory.
        outputs: output columns to analyse (default: the main metrics the campaign defines).
        event: a boolean column, a name of the campaign's ``[events]``, or an expression
            such as ``"danger_clearance_m < 0.2"``: adds its regional sensitivity (KS).

    Returns:
        A ``pyarrow.Table`` with one row per (input, output, measure): ``value`` and its
        95 % bootstrap interval ``low``, ``high`` (null with a ``note`` where undefined),
        ``n`` runs used and ``excluded`` runs whose output is undefined. Measures:
        spearman, prcc, srrc, srrc_r2, src, src_r2, and from a complete Saltelli design
        sobol_first, sobol_total (and sobol_second); with an event ks_distance, ks_p_value.
    """
    import pyarrow as pa

    analysis = json.loads(
        _native.sensitivity(os.fspath(out), None if outputs is None else list(outputs), event)
    )
    rows = analysis["rows"]
    types = {"value": pa.float64(), "low": pa.float64(), "high": pa.float64(), "n": pa.int64(), "excluded": pa.int64()}
    return pa.table(
        {c: pa.array([r[c] for r in rows], type=types.get(c, pa.string())) for c in SENSITIVITY_COLUMNS}
    )


def read(out: PathLike, polars: bool = False, sort: bool = True):
    """Read a campaign directory's rows: one row per run, inputs and outputs as columns.

    The parts are decoded by the engine and handed to pyarrow through the Arrow C data
    interface without a copy.

    Args:
        out: the campaign directory.
        polars: return a ``polars.DataFrame`` instead of a ``pyarrow.Table``.
        sort: sort the rows by ``run_id`` (parts are written in the order runs finish).

    Returns:
        A ``pyarrow.Table`` whose schema metadata holds the campaign's file metadata
        (``airdrop.campaign_spec``, ``airdrop.spec_hash``, ``airdrop.engine_version``, ...;
        see :func:`metadata`), or a ``polars.DataFrame`` of the same rows.
    """
    reader = _native.read_parts(os.fspath(out))
    table = reader.read_all()
    if sort:
        table = table.sort_by("run_id")
    if polars:
        import polars as pl

        return pl.from_arrow(table)
    return table


def metadata(out: PathLike) -> Dict[str, str]:
    """The campaign's file metadata as a dict of str: ``airdrop.campaign_spec`` (the spec
    text), ``airdrop.spec_hash``, ``airdrop.sampler``, ``airdrop.runs``, ``airdrop.seed``,
    ``airdrop.engine_version``, ``airdrop.git_revision``, ``airdrop.dispersed`` (JSON), ..."""
    reader = _native.read_parts(os.fspath(out))
    md = reader.schema.metadata or {}
    return {k.decode(): v.decode() for k, v in md.items()}
