"""run / compare / sweep: scenarios from Python (the runs themselves are Rust's)."""
from __future__ import annotations

import itertools
import json
import math
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _ballast
from .errors import InvalidInput

__all__ = ["RunResult", "run", "compare", "sweep", "SWEEP_COLUMNS"]

# The columns of `ballast sweep`'s sweep.csv after the parameter columns (same order), as the
# simulator defines them (`ballast_sim::sweep::COLUMNS`).
SWEEP_COLUMNS: List[str] = list(_ballast.SWEEP_COLUMNS)


def _toml_key(k: Any) -> str:
    if not isinstance(k, str):
        raise InvalidInput(f"InvalidOption: scenario key {k!r} is not a string", "InvalidOption")
    if k and all(c.isalnum() or c in "-_" for c in k):
        return k
    return json.dumps(k)


def _toml_value(v: Any) -> str:
    """A TOML literal for a Python value (bool, int, float, str, sequence, mapping, ndarray)."""
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, (str, os.PathLike)):
        return json.dumps(os.fspath(v))
    if isinstance(v, np.ndarray):
        return _toml_value(v.tolist())
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise InvalidInput(f"InvalidOption: cannot write {type(v).__name__} {v!r} as a scenario value", "InvalidOption")


def _toml_document(d: Mapping[str, Any]) -> str:
    lines: List[str] = []
    tables = []
    for k, v in d.items():
        if isinstance(v, Mapping):
            tables.append((k, v))
        else:
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    for k, t in tables:
        lines.append(f"[{_toml_key(k)}]")
        for k2, v2 in t.items():
            lines.append(f"{_toml_key(k2)} = {_toml_value(v2)}")
    return "\n".join(lines) + "\n"


def _source(scenario: Union[str, os.PathLike, Mapping[str, Any]]):
    """(scenario, is_text) for the native functions."""
    if isinstance(scenario, Mapping):
        return _toml_document(scenario), True
    if isinstance(scenario, (str, os.PathLike)):
        return os.fspath(scenario), False
    raise InvalidInput("InvalidOption: scenario: expected a path or a dict", "InvalidOption")


def _overrides(overrides: Optional[Mapping[str, Any]]) -> List[str]:
    if overrides is None:
        return []
    if not isinstance(overrides, Mapping):
        raise InvalidInput("InvalidOption: overrides: expected a dict of dotted key -> value", "InvalidOption")
    return [f"{k}={_toml_value(v)}" for k, v in overrides.items()]


class RunResult:
    """What one run recorded.

    ``t`` (T,) s; ``x`` (T, n) the state ([q; qd] for arms); ``u`` (T, m) the applied inputs;
    ``data`` (T, W) every recorded column, named by ``columns`` (``t``, the states, ``u*``,
    ``u_cmd*``, ``V``, ``riccati_residual``, ``saturated``, ``fastest_pole``, then the
    actuator's extras), the CSV that ``ballast run`` writes; ``summary`` the dict of
    ``ballast run --json``. A run that failed part-way has ``summary["failure"]`` set and the
    rows up to the failure.
    """

    __slots__ = ("columns", "data", "n", "m", "summary")

    def __init__(self, columns: List[str], data: np.ndarray, n: int, m: int, summary: Dict[str, Any]):
        self.columns = list(columns)
        self.data = data
        self.n = n
        self.m = m
        self.summary = summary

    @property
    def t(self) -> np.ndarray:
        return self.data[:, 0]

    @property
    def x(self) -> np.ndarray:
        return self.data[:, 1 : 1 + self.n]

    @property
    def u(self) -> np.ndarray:
        return self.data[:, 1 + self.n : 1 + self.n + self.m]

    def column(self, name: str) -> np.ndarray:
        """One recorded column by name."""
        return self.data[:, self.columns.index(name)]

    def to_pandas(self):
        """The recorded columns as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.data, columns=self.columns)

    def __repr__(self) -> str:
        return (
            f"RunResult(controller={self.summary.get('controller')!r}, rows={len(self.data)}, "
            f"n={self.n}, m={self.m}, failure={self.summary.get('failure')!r})"
        )


def run(scenario, overrides: Optional[Mapping[str, Any]] = None) -> RunResult:
    """Run a scenario (a TOML path, or a dict of its tables) as ``ballast run`` does.

    ``overrides`` maps dotted keys to values (``{"controller.kind": "sdre", "sim.duration": 2}``),
    like ``--set``. Raises ``ScenarioError`` for a bad scenario; a run that fails part-way returns
    its rows with ``summary["failure"]`` set.
    """
    src, is_text = _source(scenario)
    names, data, n, m, summary = _ballast._run(src, is_text, _overrides(overrides))
    return RunResult(names, data, n, m, json.loads(summary))


def compare(
    scenario,
    controllers: Iterable[str] = ("sdre", "sddre", "lqr", "pd-gravity"),
    overrides: Optional[Mapping[str, Any]] = None,
    gravity_compensation: Sequence[bool] = (True, False),
) -> Dict[str, RunResult]:
    """One scenario under several controller kinds, each with and without gravity compensation
    (as ``ballast compare``): ``{"sdre+gc": RunResult, "sdre no-gc": RunResult, ...}``."""
    if isinstance(controllers, str):
        controllers = [c for c in controllers.split(",") if c]
    out: Dict[str, RunResult] = {}
    for kind in controllers:
        for gc in gravity_compensation:
            ov = dict(overrides or {})
            ov["controller.kind"] = kind
            ov["controller.gravity_compensation"] = bool(gc)
            out[f"{kind}{'+gc' if gc else ' no-gc'}"] = run(scenario, ov)
    return out


def _grid(params: Mapping[str, Sequence[Any]]):
    if not isinstance(params, Mapping) or not params:
        raise InvalidInput("InvalidOption: params: expected a non-empty dict of key -> list of values", "InvalidOption")
    keys = list(params)
    axes = []
    for k in keys:
        vals = params[k]
        if isinstance(vals, (str, bytes)) or not isinstance(vals, Iterable):
            raise InvalidInput(f"InvalidOption: params[{k!r}]: expected a list of values", "InvalidOption")
        vals = list(vals)
        if not vals:
            raise InvalidInput(f"InvalidOption: params[{k!r}]: no values", "InvalidOption")
        axes.append(vals)
    # the first axis varies slowest, as in `ballast sweep`
    return keys, list(itertools.product(*axes))


def _row(keys, point, result):
    summary, error = result
    row = dict(zip(keys, point))
    if summary is None:
        row.update({c: None for c in SWEEP_COLUMNS})
        row["failure"] = error
        return row
    s = json.loads(summary)
    row.update(
        max_abs_joint_error_rad=s["max_abs_joint_error_rad"],
        final_tip_error_mm=s["final_tip_error_mm"],
        position_error_mm=s["position_error_mm"],
        peak_input_max=max([0.0] + [abs(v) for v in s["peak_input"]]),
        saturated_steps=s["saturated_steps"],
        control_steps=s["control_steps"],
        fastest_closed_loop_pole=s["fastest_closed_loop_pole"],
        wall_s=s["wall_s"],
        failure=s["failure"],
        failure_time_s=s["failure_time_s"],
        pole_hold_product=s["pole_hold_product"],
        warnings=" | ".join(s["warnings"]),
    )
    return row


def _sweep_shard(src, is_text, points, index, count, jobs):
    """Run shard ``index`` of ``count`` of the grid and return its part (the text of a
    ``ballast sweep --shard`` part); a top-level function so that Dask can ship it."""
    return _ballast._sweep_shard(src, is_text, points, index, count, jobs)


def sweep(
    scenario,
    params: Optional[Mapping[str, Sequence[Any]]] = None,
    overrides: Optional[Mapping[str, Any]] = None,
    jobs: Optional[int] = None,
    client=None,
    shards: Optional[int] = None,
    *,
    sample: Optional[Mapping[str, str]] = None,
    samples: int = 100,
    seed: int = 0,
):
    """A scenario over the cartesian grid of ``params`` (dotted key -> list of values), in
    parallel: the table of ``ballast sweep`` (the parameter columns, then ``SWEEP_COLUMNS``; a
    point whose run could not be set up has its error in ``failure``), one row per point in grid
    order (first key slowest). Returns a ``pandas.DataFrame`` when pandas is installed, else a
    list of dicts. Every point is checked before anything runs (``ScenarioError``).

    ``sample``: Monte Carlo as ``ballast sweep --sample KEY=DIST --samples N --seed S``: a dict
    dotted key -> ``"uniform(a,b)"``, ``"normal(mu,sigma)"`` or ``"loguniform(a,b)"``; every grid
    point (``params`` may then be omitted: one point) gets ``samples`` draws, sample k drawn from
    ``seed`` and k only (the CLI's draws, by the same Rust code), and the table has the CLI's
    extra columns: the sampled keys, ``run`` and ``seed`` (of the sample) after the parameters.
    Each grid point is validated with its first sample, as the CLI does.

    ``jobs``: threads per process (default all cores). ``client``: a ``dask.distributed.Client``;
    the grid is then cut into ``shards`` (default: twice the number of workers) deterministic
    contiguous slices by run index (``shard_bounds``, the slicing of ``ballast sweep --shard``),
    each run on a worker into a part as ``ballast sweep --shard I/N`` writes, and the parts merged
    by the Rust merge of ``ballast sweep-merge`` (which refuses a missing or repeated shard) in
    grid order.
    """
    src, is_text = _source(scenario)
    base = _overrides(overrides)
    if sample is None:
        keys, points = _grid(params)
        draws, skeys = [(None, [], [])], []
    else:
        if not isinstance(sample, Mapping) or not sample:
            raise InvalidInput("InvalidOption: sample: expected a dict of key -> distribution", "InvalidOption")
        for name, value in (("samples", samples), ("seed", seed)):
            if isinstance(value, bool) or not isinstance(value, int) or value < (1 if name == "samples" else 0):
                raise InvalidInput(f"InvalidOption: {name}: {value!r}, expected a {'positive' if name == 'samples' else 'non-negative'} integer", "InvalidOption")
        keys, points = _grid(params) if params else ([], [()])
        skeys, draws = _ballast._samples([f"{k}={d}" for k, d in sample.items()], seed, samples)
    grid = [base + [f"{k}={_toml_value(v)}" for k, v in zip(keys, p)] for p in points]
    _ballast._check(src, is_text, [g + draws[0][2] for g in grid])
    lists = [g + d[2] for g in grid for d in draws]
    if jobs is not None and (not isinstance(jobs, int) or jobs < 1):
        raise InvalidInput(f"InvalidOption: jobs: {jobs!r}, expected a positive integer", "InvalidOption")
    if client is None:
        results = _ballast._sweep(src, is_text, lists, jobs or 0)
    else:
        results = _dask_sweep(client, src, is_text, lists, jobs, shards)
    rows = []
    for r, res in enumerate(results):
        p, (s_seed, values, _) = points[r // len(draws)], draws[r % len(draws)]
        if sample is None:
            rows.append(_row(keys, p, res))
        else:
            rows.append(_row(keys + skeys + ["run", "seed"], tuple(p) + tuple(values) + (r, s_seed), res))
    columns = keys + (skeys + ["run", "seed"] if sample is not None else []) + SWEEP_COLUMNS
    try:
        import pandas as pd
    except ImportError:
        return rows
    return pd.DataFrame(rows, columns=columns)


def shard_bounds(total: int, index: int, count: int):
    """[start, end) of slice ``index`` of ``count`` of ``total`` runs: contiguous, sizes
    differing by at most one, the larger ones first -- the slicing of ``ballast sweep --shard
    I/N`` (the Rust function ``ballast_sim::sweep::shard_bounds``)."""
    return _ballast._shard_bounds(total, index, count)


def _dask_sweep(client, src, is_text, lists, jobs, shards):
    if shards is None:
        try:
            workers = len(client.scheduler_info().get("workers", {})) or 1
        except Exception:  # pragma: no cover - older clients
            workers = 1
        shards = 2 * workers
    if not isinstance(shards, int) or shards < 1:
        raise InvalidInput(f"InvalidOption: shards: {shards!r}, expected a positive integer", "InvalidOption")
    shards = min(shards, max(len(lists), 1))
    n = shards
    futures = client.map(
        _sweep_shard, [src] * n, [is_text] * n, [lists] * n, list(range(n)), [n] * n, [jobs or 1] * n, pure=False
    )
    # Each part records its grid, shard and range; the Rust merge checks them (no shard missing
    # or twice, one grid) and returns the rows in grid order.
    return _ballast._sweep_merge(client.gather(futures))
