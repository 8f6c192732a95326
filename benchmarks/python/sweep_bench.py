"""Sweep throughput: runs per second of a 1,000-run sweep of a small FMU (BouncingBall,
3 s, 300 communication steps, the coefficient of restitution on a grid), by

- drake sweep (the CLI, the Rust engine) at --jobs 1 and 2,
- drake_fmu.sweep at jobs=1 and 2 (the same engine through the Python package),
- drake_fmu.sweep over a 2-worker Dask LocalCluster (one thread per worker),
- fmpy.simulate_fmu mapped over the same LocalCluster (fmpy's parameter-variation way: the
  FMU extracted once, one task per run),

and the Python call overhead per simulate (a one-step run) of drake_fmu against fmpy.

The machine's own scaling ceiling, in the same repeats: `compute_ceiling.c` (compiled here
with `cc -O2 -pthread`) runs the same number of independent CPU-only work items (a fixed
integer loop in registers, no allocation, nothing shared but one atomic claim per item),
each as long as one run of `drake sweep --jobs 1` in the first repeat, on 1 and 2 threads;
its 2/1 ratio is printed beside the sweep's. A 1-run `drake sweep` (best of 3) gives the
fixed cost of a process (start, unzip, load): the sweep's 2/1 ratio on the runs alone is
taken with it subtracted.

    scripts/python-package.sh   # builds the package into target/python-package-venv
    target/python-package-venv/bin/python benchmarks/python/sweep_bench.py [--repeat 3]
"""

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import drake_fmu

REPO = Path(__file__).resolve().parents[2]
N = 1000
STOP = 3.0
VALUES = np.linspace(0.5, 0.9, N)


def fmpy_run(unzipdir, cor):
    import fmpy

    r = fmpy.simulate_fmu(
        unzipdir, stop_time=STOP, start_values={"cor": float(cor)}, output=["q", "qdot"]
    )
    return float(r["q"][-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    import fmpy
    from dask.distributed import Client, LocalCluster

    tmp = Path(tempfile.mkdtemp(prefix="sweep-bench-"))
    [fmu] = drake_fmu.export(["BouncingBall"], tmp)
    unzipdir = fmpy.extract(str(fmu))
    drake = REPO / "target" / "release" / "drake"
    grid = {"cor": (0.5, 0.9, N)}
    kw = dict(grid=grid, outputs=["q", "qdot"], stop_time=STOP)
    results = {}

    def record(name, seconds, runs=N):
        results.setdefault(name, []).append(runs / seconds)

    ceiling = tmp / "compute_ceiling"
    subprocess.run(
        [os.environ.get("CC", "cc"), "-O2", "-pthread",
         str(Path(__file__).with_name("compute_ceiling.c")), "-o", str(ceiling)],
        check=True,
    )

    def compute(items, iters, threads):
        out = subprocess.run([str(ceiling), str(items), str(iters), str(threads)],
                             check=True, capture_output=True, text=True)
        return float(out.stdout)

    # Seconds per iteration of the work loop (best of 3), to size an item as one run.
    per_iter = min(compute(200, 100_000, 1) for _ in range(3)) / (200 * 100_000)
    iters = None

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, Client(cluster) as client:
        # Warm the workers (imports, the FMU shipped and opened) outside the timings.
        drake_fmu.sweep(fmu, client=client, grid={"cor": (0.5, 0.9, 8)}, stop_time=0.1)
        client.gather(client.map(fmpy_run, [unzipdir] * 2, [0.5, 0.6], pure=False))
        for rep in range(args.repeat):
            for jobs in (1, 2):
                out = tmp / "cli.csv"
                t = time.perf_counter()
                subprocess.run(
                    [str(drake), "sweep", str(fmu), "--grid", f"cor=0.5:0.9:{N}", "--outputs",
                     "q,qdot", "--stop-time", str(STOP), "--jobs", str(jobs), "--no-progress",
                     "-o", str(out)],
                    check=True, capture_output=True,
                )
                record(f"drake sweep --jobs {jobs}", time.perf_counter() - t)
                t = time.perf_counter()
                df = drake_fmu.sweep(fmu, jobs=jobs, **kw)
                record(f"drake_fmu.sweep(jobs={jobs})", time.perf_counter() - t)
                assert df["error"].isna().all()
            # The fixed cost of a `drake sweep` process (start, unzip, load, one run), best
            # of 3: the serial part the 1 -> 2 jobs scaling cannot shorten.
            fixed = []
            for _ in range(3):
                t = time.perf_counter()
                subprocess.run(
                    [str(drake), "sweep", str(fmu), "--grid", "cor=0.5:0.5:1", "--outputs",
                     "q,qdot", "--stop-time", str(STOP), "--jobs", "1", "--no-progress",
                     "-o", str(tmp / "one.csv")],
                    check=True, capture_output=True,
                )
                fixed.append(time.perf_counter() - t)
            results.setdefault("fixed", []).append(min(fixed))
            if iters is None:
                iters = max(1, round(1.0 / results["drake sweep --jobs 1"][0] / per_iter))
            for threads in (1, 2):
                record(f"pure compute, {threads} thread(s)", compute(N, iters, threads))
            t = time.perf_counter()
            dd = drake_fmu.sweep(fmu, client=client, **kw)
            record("drake_fmu.sweep(client=LocalCluster(2))", time.perf_counter() - t)
            t = time.perf_counter()
            q = client.gather(client.map(fmpy_run, [unzipdir] * N, VALUES, pure=False))
            record("fmpy.simulate_fmu over LocalCluster(2)", time.perf_counter() - t)
            assert np.allclose(q, dd["q"], rtol=1e-9, atol=1e-12)
            print(f"repeat {rep + 1}/{args.repeat} done", file=sys.stderr)

    # Python call overhead: a one-step run (stop = one communication step).
    overhead = {}
    model = drake_fmu.Model(fmu)
    for name, call, reps in [
        ("drake_fmu.simulate(Model)", lambda: drake_fmu.simulate(model, stop_time=0.01), 300),
        ("drake_fmu.simulate(path)", lambda: drake_fmu.simulate(fmu, stop_time=0.01), 100),
        ("fmpy.simulate_fmu(extracted dir)",
         lambda: fmpy.simulate_fmu(unzipdir, stop_time=0.01), 100),
        ("fmpy.simulate_fmu(path)", lambda: fmpy.simulate_fmu(str(fmu), stop_time=0.01), 50),
    ]:
        call()
        per = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            for _ in range(reps):
                call()
            per.append((time.perf_counter() - t) / reps * 1e3)
        overhead[name] = per

    print(f"\nmachine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, {args.repeat} repeats")
    print(f"\n{N}-run sweep of BouncingBall (stop {STOP} s, 300 steps): runs per second, "
          "min - max over the repeats")
    print(f"{'':46} {'runs/s, min - max':>20}   each repeat")
    for name, v in results.items():
        if name != "fixed":
            each = " ".join(f"{x:.0f}" for x in v)
            print(f"{name:46} {min(v):9.0f} - {max(v):8.0f}   {each}")
    f0 = results["fixed"]
    each = " ".join(f"{x * 1e3:.1f}" for x in f0)
    print(f"{'drake sweep of 1 run (the fixed cost), ms':46} {min(f0) * 1e3:9.1f} - "
          f"{max(f0) * 1e3:8.1f}   {each}")
    fm = results["fmpy.simulate_fmu over LocalCluster(2)"]
    ours = results["drake_fmu.sweep(client=LocalCluster(2))"]
    # Ratios within each repeat (measured back to back), then their range.
    ratio = [o / f for o, f in zip(ours, fm)]
    print(f"\nours / fmpy on the same LocalCluster, per repeat: {min(ratio):.0f}x - "
          f"{max(ratio):.0f}x")
    j1, j2 = results["drake sweep --jobs 1"], results["drake sweep --jobs 2"]
    # Per core: one job of ours against one of fmpy's two workers (on a loaded machine the
    # two workers get less than two cores, which flatters this ratio).
    core = [a / (f / 2) for a, f in zip(j1, fm)]
    print(f"drake sweep --jobs 1 / fmpy per worker, per repeat: {min(core):.0f}x - "
          f"{max(core):.0f}x")
    scale = [b / a for a, b in zip(j1, j2)]
    print(f"drake sweep 1 -> 2 jobs, per repeat: {min(scale):.2f}x - {max(scale):.2f}x")
    # The runs alone: each sweep's time less the fixed cost of its repeat.
    runs_only = [(N / a - f) / (N / b - f) for a, b, f in zip(j1, j2, f0)]
    print(f"drake sweep 1 -> 2 jobs, the runs alone (less the fixed cost), per repeat: "
          f"{min(runs_only):.2f}x - {max(runs_only):.2f}x")
    c1, c2 = results["pure compute, 1 thread(s)"], results["pure compute, 2 thread(s)"]
    cscale = [b / a for a, b in zip(c1, c2)]
    print(f"pure compute 1 -> 2 threads ({N} items of {iters} iterations, "
          f"{iters * per_iter * 1e3:.3f} ms each), per repeat: "
          f"{min(cscale):.2f}x - {max(cscale):.2f}x")
    print("per repeat, sweep 2/1 | runs alone 2/1 | compute 2/1: "
          + ", ".join(f"{a:.2f}x | {r:.2f}x | {b:.2f}x"
                      for a, r, b in zip(scale, runs_only, cscale)))
    print("\nPython call overhead per simulate (one step), ms, min - max over the repeats")
    for name, v in overhead.items():
        print(f"{name:46} {min(v):9.3f} - {max(v):8.3f}")


if __name__ == "__main__":
    main()
