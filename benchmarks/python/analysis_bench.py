"""The peers of examples/benches/analysis.rs (the Rust bench runs this script and prints both
sides in one table): pydrake's linearization of a URDF arm (FirstOrderTaylorApproximation on
MultibodyPlant, autodiff), pydrake's RegionOfAttraction (one SOS program on its bundled
solver) for the cubic and the reversed Van der Pol oscillator, and scipy's Lyapunov solvers.

Times are medians of repeated runs (at least 5 and at least --min-seconds per case), in
seconds per call, Python call overhead included (what a user of these libraries pays).
The Lyapunov test matrices follow the Rust bench's formula:
A[i][j] = 2 sin(0.37 (7 i + 13 j + 3)) - 0.8 n [i == j], Q[i][i] = 1 + i % 3,
Q[i][j] = 0.2 / (1 + |i - j|); the discrete case uses A / (2 |A|_F).

    target/pyenv/bin/python benchmarks/python/analysis_bench.py --urdf examples/urdf/Iiwa7.urdf \
        --sizes 10,50,100,200 --json target/analysis_bench.json [--only lyapunov]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time

import numpy as np
import scipy
import scipy.linalg as sl


def timed(fn, min_seconds):
    times = []
    start = time.perf_counter()
    while len(times) < 5 or time.perf_counter() - start < min_seconds:
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def write_json(out, path):
    """Writes `out` as JSON to `path`, or to stdout without one."""
    text = json.dumps(out, indent=1)
    if path:
        with open(path, "w") as f:
            f.write(text)
    else:
        print(text)


def lyapunov_case(n, min_seconds):
    i = np.arange(n)[:, None]
    j = np.arange(n)[None, :]
    a = 2.0 * np.sin(0.37 * (7 * i + 13 * j + 3)) - 0.8 * n * (i == j)
    q = np.where(i == j, 1.0 + (i % 3), 0.2 / (1.0 + np.abs(i - j)))
    ad = a / (2.0 * np.linalg.norm(a))
    xc = sl.solve_continuous_lyapunov(a.T, -q)
    xd = sl.solve_discrete_lyapunov(ad.T, q)
    return {
        "n": n,
        "continuous_s": timed(lambda: sl.solve_continuous_lyapunov(a.T, -q), min_seconds),
        "discrete_s": timed(lambda: sl.solve_discrete_lyapunov(ad.T, q), min_seconds),
        "continuous_trace": float(np.trace(xc)),
        "discrete_trace": float(np.trace(xd)),
    }


def linearize_case(path, min_seconds):
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.systems.primitives import FirstOrderTaylorApproximation

    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(path)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    n, m = plant.num_positions(), plant.num_actuators()
    q = [1.5 * math.sin(1.1 * k + 0.2) for k in range(n)]
    v = [2.0 * math.cos(0.9 * k) for k in range(n)]
    plant.get_actuation_input_port().FixValue(ctx, np.array([0.3 * k for k in range(m)]))
    plant.SetPositionsAndVelocities(ctx, np.array(q + v))
    args = dict(input_port_index=plant.get_actuation_input_port().get_index(),
                output_port_index=plant.get_state_output_port().get_index())
    lin = FirstOrderTaylorApproximation(plant, ctx, **args)
    return {
        "urdf": path,
        "states": 2 * n,
        "inputs": m,
        "seconds": timed(lambda: FirstOrderTaylorApproximation(plant, ctx, **args), min_seconds),
        "A": lin.A().tolist(),
        "B": lin.B().tolist(),
    }


def roa_cases(min_seconds):
    from pydrake.symbolic import Variable, Evaluate
    from pydrake.systems.analysis import RegionOfAttraction
    from pydrake.systems.primitives import SymbolicVectorSystem

    out = []
    x = Variable("x")
    cubic = SymbolicVectorSystem(state=[x], dynamics=[-x + x**3], output=[x])
    x1, x2 = Variable("x1"), Variable("x2")
    vdp = SymbolicVectorSystem(state=[x1, x2], dynamics=[-x2, x1 - (1 - x1**2) * x2],
                               output=[x1, x2])
    for name, system, probe in [("cubic", cubic, [0.3]), ("van_der_pol_reversed", vdp, [0.3, 0.2])]:
        ctx = system.CreateDefaultContext()
        ctx.SetContinuousState(np.zeros(len(probe)))
        v = RegionOfAttraction(system, ctx)
        env = dict(zip(v.GetVariables(), probe))
        out.append({
            "name": name,
            "seconds": timed(lambda: RegionOfAttraction(system, ctx), min_seconds),
            # The region is V <= 1; the value at the probe point, to compare with ours.
            "v_at_probe": float(v.Evaluate(env)),
            "probe": probe,
        })
    return out


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--urdf", default=None)
    ap.add_argument("--sizes", default="10,50,100,200")
    ap.add_argument("--min-seconds", type=float, default=0.3)
    ap.add_argument("--json", default=None)
    ap.add_argument("--only", choices=["linearize", "roa", "lyapunov"], default=None,
                    help="run one part only")
    args = ap.parse_args(argv)
    from importlib import metadata
    runs = lambda part: args.only in (None, part)
    out = {
        "python": sys.version.split()[0],
        "scipy": scipy.__version__,
    }
    if runs("lyapunov"):
        out["lyapunov"] = [lyapunov_case(int(n), args.min_seconds) for n in args.sizes.split(",")]
    try:
        out["drake_version"] = metadata.version("drake")
        if args.urdf and runs("linearize"):
            out["linearize"] = linearize_case(args.urdf, args.min_seconds)
        if runs("roa"):
            out["roa"] = roa_cases(args.min_seconds)
    except Exception as e:  # pydrake absent or failing: scipy's columns only
        out["pydrake_error"] = repr(e)
    write_json(out, args.json)


if __name__ == "__main__":
    main(sys.argv[1:])
