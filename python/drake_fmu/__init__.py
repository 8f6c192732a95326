"""drake_fmu: FMUs and SSPs in drake-rs's bundled master, from Python.

``simulate`` has fmpy's call shape (``fmpy.simulate_fmu`` -> ``drake_fmu.simulate``) and
returns a numpy structured array with fmpy's column names (``time``, then the outputs in
fmpy's order), the same numbers as ``drake simulate``. ``sweep`` runs a parameter sweep or a
Monte Carlo study on all cores (the engine of ``drake sweep``) or on a Dask cluster
(``client=``). ``export`` writes FMUs of the compiler-free kinds (``drake export``), ``lqr``
designs a linear-quadratic regulator. Errors raise :class:`DrakeError` with the ``drake``
command's message; the GIL is released while a model runs.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import uuid
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ._native import DrakeError, Model, lqr
from ._native import export as _export

__all__ = ["DrakeError", "Model", "export", "fixed_point", "linearize", "lqr", "simulate", "sweep"]


def _input_table(input: Any) -> tuple[list[str], list[float], list[list[float]]] | None:
    """fmpy's input (a structured array, ``time`` first) as names, times and columns."""
    if input is None:
        return None
    names = getattr(getattr(input, "dtype", None), "names", None)
    if not names or names[0] != "time":
        raise DrakeError("input: expected a numpy structured array whose first field is 'time'")
    times = np.asarray(input["time"], dtype=np.float64).tolist()
    columns = [np.asarray(input[n], dtype=np.float64).tolist() for n in names[1:]]
    return list(names[1:]), times, columns


def _structured(names: Sequence[str], rows: np.ndarray) -> np.ndarray:
    """Rows ``[t, y...]`` (float64, C order) as a structured array, without copying."""
    dtype = np.dtype([("time", np.float64)] + [(n, np.float64) for n in names])
    return np.ascontiguousarray(rows).view(dtype).reshape(rows.shape[0])


def simulate(
    filename: str | os.PathLike[str] | Model,
    start_time: float | None = None,
    stop_time: float | None = None,
    output_interval: float | None = None,
    start_values: Mapping[str, float | int | bool | str] = {},
    input: np.ndarray | None = None,
    fmi_type: str | None = None,
    relative_tolerance: float | None = None,
    output: Sequence[str] | None = None,
    record_events: bool = True,
) -> np.ndarray:
    """Simulates an FMU (FMI 2.0 or 3.0) or an SSP, as ``fmpy.simulate_fmu`` does.

    Args:
        filename: the ``.fmu``, ``.ssp`` or ``.ssd`` file (or a :class:`Model` opened once).
        start_time, stop_time: default the model's default experiment, else 0 and start + 1.
        output_interval: the communication step and output interval (default the default
            experiment's step, else (stop - start) / 500).
        start_values: parameters and start values by name (SSP: ``component.name``).
        input: a structured array with ``time`` first and one field per input, interpolated
            linearly (held outside its span).
        fmi_type: ``'CoSimulation'`` or ``'ModelExchange'`` (default Co-Simulation when the
            FMU has it).
        relative_tolerance: the FMUs' solver tolerance (``drake simulate --tolerance``).
        output: the result columns to keep (default: all outputs).
        record_events: as fmpy for Model Exchange, two rows at each event inside a step.

    Returns:
        A structured array: ``time`` and one float64 field per output, fmpy's names and order.

    Raises:
        DrakeError: a malformed FMU, an unknown variable, bad settings, or a failed run (the
            message is ``drake simulate``'s).
    """
    model = _model(filename)
    options = dict(
        start_time=start_time,
        stop_time=stop_time,
        output_interval=output_interval,
        start_values=dict(start_values),
        fmi_type=fmi_type,
        relative_tolerance=relative_tolerance,
        record_events=record_events,
    )
    names, rows = model.simulate(options, _input_table(input))
    result = _structured(names, rows)
    if output is not None:
        missing = [n for n in output if n not in names]
        if missing:
            raise DrakeError(
                f"{model.filename}: output {', '.join(map(repr, missing))}: no result column "
                f"of this name (it has: {', '.join(names)})"
            )
        result = result[["time", *output]]
    return result


def _grid_text(name: str, g: Any) -> str:
    if isinstance(g, str):
        return f"{name}={g}"
    lo, hi, n = g
    return f"{name}={float(lo)!r}:{float(hi)!r}:{int(n)}"


def _sample_text(name: str, s: Any) -> str:
    if isinstance(s, str):
        return f"{name}={s}"
    kind, p, q = s
    return f"{name}={kind}({float(p)!r},{float(q)!r})"


def _spec(**kw: Any) -> dict[str, Any]:
    grid = kw.pop("grid") or {}
    sample = kw.pop("sample") or {}
    spec = {k: v for k, v in kw.items() if v is not None}
    spec["grid"] = [_grid_text(n, g) for n, g in grid.items()]
    spec["sample"] = [_sample_text(n, s) for n, s in sample.items()]
    if "outputs" in spec:
        spec["outputs"] = list(spec["outputs"])
    spec["start_values"] = dict(spec.get("start_values", {}))
    return spec


# The arguments of sweep() that describe the runs (the others say where they run).
_SPEC_KEYS = (
    "grid", "sample", "samples", "seed", "seed_parameter", "outputs", "reduce", "start_time",
    "stop_time", "output_interval", "start_values", "fmi_type", "relative_tolerance",
    "fresh_instances",
)


def sweep(
    filename: str | os.PathLike[str],
    grid: Mapping[str, Any] | None = None,
    sample: Mapping[str, Any] | None = None,
    samples: int = 1,
    seed: int = 0,
    seed_parameter: str | None = None,
    outputs: Sequence[str] | None = None,
    reduce: str = "final",
    start_time: float | None = None,
    stop_time: float | None = None,
    output_interval: float | None = None,
    start_values: Mapping[str, float | int | bool | str] = {},
    fmi_type: str | None = None,
    relative_tolerance: float | None = None,
    jobs: int = 0,
    client: Any = None,
    batch_size: int | None = None,
    progress: bool = False,
    fresh_instances: bool = False,
):
    """Runs a parameter sweep or Monte Carlo study: one row per run (a pandas DataFrame).

    The runs are the cartesian product of ``grid`` (the last variable fastest) times
    ``samples`` draws of ``sample``; run ``r``'s random numbers come from ``(seed, r)``
    only, so the results are the same for any ``jobs``, on one machine or on a cluster.

    Args:
        filename: the FMU or SSP.
        grid: ``{name: (lo, hi, n)}`` or ``{name: "lo:hi:n"}``: n values from lo to hi.
        sample: ``{name: ("normal", mu, sigma)}`` or ``{name: "uniform(a,b)"}``
            (``uniform``, ``normal``, ``lognormal``).
        samples: draws per grid point.
        seed: the sweep's seed.
        seed_parameter: a model parameter (LinearGaussian's ``seed``) given a fresh integer
            seed per run.
        outputs: the outputs to keep (default: all).
        reduce: ``'final'``, ``'max'``, ``'min'`` or ``'mean'`` (time average).
        start_time, stop_time, output_interval, start_values, fmi_type, relative_tolerance:
            every run's settings, as in :func:`simulate`.
        jobs: threads on this machine (0: one per core); ignored with ``client``.
        client: a ``dask.distributed.Client``: the FMU's bytes are shipped once to each
            worker, the runs go out in batches of ``batch_size`` (default: four batches per
            worker) and come back as one table.
        progress: a progress bar with the time left (local sweeps, on a terminal).
        fresh_instances: a new FMU instance for every run; by default each worker resets its
            Co-Simulation instance between runs (``fmi2Reset``), which gives the same numbers
            (``drake sweep --fresh-instances``).

    Returns:
        A DataFrame with ``run``, the variables, the reduced outputs and ``error`` (None, or
        why the run failed: its outputs are then NaN).

    Raises:
        DrakeError: a malformed FMU, unknown variable or output names, a malformed sweep.
    """
    arguments = locals()
    spec = _spec(**{k: arguments[k] for k in _SPEC_KEYS})
    path = os.fspath(filename)
    model = Model(path)
    n = model.sweep_size(spec)
    if client is None:
        return _frame([model.sweep(spec, 0, n, jobs, progress)])
    # Check names and settings here, where the error is readable, before shipping anything.
    model.sweep(spec, 0, 0, 1, False)
    return _dask_sweep(client, path, spec, n, batch_size)


def _frame(parts: Sequence[dict[str, Any]]):
    """One DataFrame from the column dicts of batches of runs (``error`` as objects: None or
    the message)."""
    import pandas as pd

    columns = {
        k: (
            pd.Series([e for p in parts for e in p[k]], dtype=object)
            if k == "error"
            else np.concatenate([p[k] for p in parts])
        )
        for k in parts[0]
    }
    return pd.DataFrame(columns)


def _dask_sweep(client: Any, path: str, spec: dict[str, Any], n: int, batch_size: int | None):
    data = Path(path).read_bytes()
    # One copy per worker (broadcast), referenced by every task.
    [blob] = client.scatter([data], broadcast=True, hash=False)
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    batch = batch_size or max(1, math.ceil(n / (4 * workers)))
    tag = uuid.uuid4().hex[:8]
    futures = [
        client.submit(
            _run_batch,
            blob,
            path,
            spec,
            a,
            min(a + batch, n),
            key=f"drake-sweep-{tag}-{a}",
            pure=False,
        )
        for a in range(0, n, batch)
    ]
    parts = client.gather(futures)
    client.cancel([blob])
    return _frame(parts)


_WORKER_MODELS: dict[tuple[str, str], Model] = {}


def _worker_model(blob: bytes, name: str) -> Model:
    """The model of these bytes on this worker: written and opened once, then reused."""
    key = (name, hashlib.sha256(blob).hexdigest())
    model = _WORKER_MODELS.get(key)
    if model is None:
        folder = tempfile.mkdtemp(prefix="drake-fmu-")
        file = os.path.join(folder, name)
        with open(file, "wb") as f:
            f.write(blob)
        model = _WORKER_MODELS[key] = Model(file)
    return model


def _run_batch(blob: bytes, path: str, spec: dict[str, Any], start: int, stop: int):
    """A Dask task: runs ``start..stop`` of the sweep on one thread of this worker. Errors
    name the client's file ``path``, not the worker's copy."""
    model = _worker_model(blob, Path(path).name)
    columns = model.sweep(spec, start, stop, 1, False)
    copy = os.fspath(model.filename)
    columns["error"] = [e if e is None else e.replace(copy, path) for e in columns["error"]]
    return columns


def export(
    models: Sequence[str | os.PathLike[str]] = (),
    out_dir: str | os.PathLike[str] = ".",
    *,
    all: bool = False,
    linear: Sequence[str | os.PathLike[str]] = (),
    polynomial: Sequence[str | os.PathLike[str]] = (),
    fmi_version: Sequence[int] = (2,),
    args: Sequence[str] = (),
) -> list[Path]:
    """Writes FMUs without a compiler, as ``drake export``: examples by name, URDF files,
    ``.ssp`` compositions, ``linear`` and ``polynomial`` model files, or ``all`` examples.

    ``args`` passes any further ``drake export`` options (``["--step-size", "1e-3"]``).
    Returns the FMUs written. Needs the prebuilt runtime libraries (``cargo build --release
    -p drake-fmu-runtime-cdylib -p drake-fmu-composite``; found in ``$DRAKE_FMU_RUNTIME_DIR``
    or the workspace's ``target/release``).
    """
    argv = [os.fspath(m) for m in models]
    argv += ["--out-dir", os.fspath(out_dir)]
    if all:
        argv.append("--all")
    for f in linear:
        argv += ["--linear", os.fspath(f)]
    for f in polynomial:
        argv += ["--polynomial", os.fspath(f)]
    argv += ["--fmi-version", ",".join(str(v) for v in fmi_version)]
    argv += list(args)
    return [Path(p) for p in _export(argv)]


def _model(filename: str | os.PathLike[str] | Model) -> Model:
    return filename if isinstance(filename, Model) else Model(os.fspath(filename))


def linearize(
    filename: str | os.PathLike[str] | Model,
    x: Sequence[float] | None = None,
    u: Sequence[float] | None = None,
    t: float = 0.0,
    start_values: Mapping[str, float | int | bool | str] = {},
) -> dict[str, Any]:
    """Linearizes an FMU (through Model Exchange) about state ``x`` and input ``u`` at time
    ``t`` (defaults: its initial state and its inputs' start values), with core's
    linearization (exact where the FMU gives directional derivatives, else Ridders'
    differences).

    Returns:
        ``{"A", "B", "C", "D"}`` (numpy arrays) and the ``states``, ``inputs``, ``outputs``
        names of their rows and columns.
    """
    options = {"start_values": dict(start_values)}
    return _model(filename).linearize(
        options, None if x is None else list(x), None if u is None else list(u), t
    )


def fixed_point(
    filename: str | os.PathLike[str] | Model,
    x: Sequence[float] | None = None,
    u: Sequence[float] | None = None,
    start_values: Mapping[str, float | int | bool | str] = {},
) -> dict[str, Any]:
    """A fixed point (``xdot = 0``) of an FMU (through Model Exchange) from the guess ``x``
    (default its initial state) with the input held at ``u``, by core's Newton iteration.

    Returns:
        ``{"x", "u"}`` (numpy arrays), ``states`` (names) and ``residual`` (max-norm).
    """
    options = {"start_values": dict(start_values)}
    return _model(filename).fixed_point(
        options, None if x is None else list(x), None if u is None else list(u)
    )
