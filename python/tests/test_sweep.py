"""drake_fmu.sweep: the same table run by run for jobs=1, jobs=2, a two-worker Dask
LocalCluster and `drake sweep`; each run equal to drake_fmu.simulate of its parameters; a
Monte Carlo of LinearGaussian with the analytic mean and variance; bad names refused."""

import csv
import math

import numpy as np
import pandas as pd
import pytest

import drake_fmu
from conftest import run_drake

CASES = [
    ("BouncingBall", {"cor": (0.5, 0.9, 9)}, ["q", "qdot"]),
    ("Pendulum", {"b": (0.0, 1.0, 6)}, ["theta", "thetadot"]),
]


def read_cli_table(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return rows


@pytest.mark.parametrize("model, grid, outputs", CASES)
def test_a_sweep_is_the_same_for_any_jobs_on_dask_and_in_the_cli(
    fmus, client, drake_bin, tmp_path, model, grid, outputs
):
    kw = dict(grid=grid, outputs=outputs, stop_time=3.0)
    one = drake_fmu.sweep(fmus[model], jobs=1, **kw)
    two = drake_fmu.sweep(fmus[model], jobs=2, **kw)
    dask = drake_fmu.sweep(fmus[model], client=client, batch_size=2, **kw)
    assert list(one.columns) == ["run", *grid, *outputs, "error"]
    assert len(one) == next(iter(grid.values()))[2]
    assert one["error"].isna().all()
    pd.testing.assert_frame_equal(one, two, check_exact=True)
    pd.testing.assert_frame_equal(one, dask, check_exact=True)
    # drake sweep writes the same numbers (Rust's round-trip form).
    out = tmp_path / "cli.csv"
    (name, (lo, hi, n)), = grid.items()
    r = run_drake(
        drake_bin, "sweep", fmus[model], "--grid", f"{name}={lo}:{hi}:{n}",
        "--outputs", ",".join(outputs), "--stop-time", "3", "--no-progress", "-o", out,
    )
    assert r.returncode == 0, r.stderr
    cli = read_cli_table(out)
    for row, c in zip(one.itertuples(index=False), cli):
        assert float(c[name]) == getattr(row, name)
        for o in outputs:
            assert float(c[o]) == getattr(row, o)
    # Each run is the simulation of its parameters.
    for row in one.itertuples(index=False):
        res = drake_fmu.simulate(fmus[model], stop_time=3.0, start_values={name: getattr(row, name)})
        for o in outputs:
            assert res[o][-1] == getattr(row, o)
    # And the parameter matters.
    assert one[outputs[0]].nunique() > 1
    # Instances reset between runs give the numbers of a new instance per run.
    fresh = drake_fmu.sweep(fmus[model], jobs=2, fresh_instances=True, **kw)
    pd.testing.assert_frame_equal(one, fresh, check_exact=True)


def test_random_draws_depend_on_seed_and_run_only(fmus, client):
    kw = dict(
        grid={"cor": (0.6, 0.8, 3)},
        sample={"state.q": ("uniform", 5.0, 10.0), "r": "normal(1.0, 0.01)"},
        samples=4,
        seed=42,
        outputs=["q"],
        reduce="max",
        stop_time=2.0,
    )
    a = drake_fmu.sweep(fmus["BouncingBall"], jobs=2, **kw)
    b = drake_fmu.sweep(fmus["BouncingBall"], client=client, batch_size=5, **kw)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert len(a) == 12
    assert list(a["cor"]) == [0.6] * 4 + [0.7] * 4 + [0.8] * 4
    assert a["state.q"].between(5.0, 10.0).all() and a["state.q"].nunique() == 12
    # The ball starts at rest at state.q and only falls: its highest point is its start.
    np.testing.assert_allclose(a["q"], a["state.q"], rtol=1e-12)
    c = drake_fmu.sweep(fmus["BouncingBall"], jobs=1, **{**kw, "seed": 43})
    assert not np.array_equal(a["state.q"], c["state.q"])


def test_a_failed_run_is_kept_with_its_parameters(fmus, client):
    kw = dict(grid={"l": (-1.0, 1.0, 3)}, stop_time=1.0)
    local = drake_fmu.sweep(fmus["Pendulum"], jobs=2, **kw)
    dask = drake_fmu.sweep(fmus["Pendulum"], client=client, **kw)
    pd.testing.assert_frame_equal(local, dask, check_exact=True)
    assert local["l"].tolist() == [-1.0, 0.0, 1.0]
    assert local["error"].notna().tolist() == [False, True, False]
    assert "not finite" in local["error"][1]
    assert math.isnan(local["theta"][1]) and np.isfinite(local["theta"][[0, 2]]).all()


def test_a_monte_carlo_of_linear_gaussian_matches_the_analytic_moments(fmus, client):
    """x(T) of xdot = -x + w from x = 0, T = 2 a noise sample instant (n = 200, tau = 0.01):
    Gaussian, mean 0, variance V (1 - exp(-2 T)) with V = tanh(tau/2)/tau. For N runs the
    sample mean's standard deviation is sigma/sqrt(N) and the sample variance's
    sigma^2 sqrt(2/(N-1)); each must be within 5 of them (a false alarm below 1e-6)."""
    n = 2000
    kw = dict(seed_parameter="seed", samples=n, seed=5, stop_time=2.0, outputs=["y"])
    df = drake_fmu.sweep(fmus["LinearGaussian"], jobs=2, **kw)
    assert df["error"].isna().all() and df["seed"].nunique() == n
    tau = 0.01
    sigma2 = math.tanh(tau / 2) / tau * (1.0 - math.exp(-2.0 * 2.0))
    mean, var = df["y"].mean(), df["y"].var(ddof=1)
    assert abs(mean) < 5 * math.sqrt(sigma2 / n), (mean, sigma2)
    assert abs(var - sigma2) < 5 * sigma2 * math.sqrt(2 / (n - 1)), (var, sigma2)
    # The same draws on the cluster (a slice of the study, to keep the test short).
    small = dict(kw, samples=200)
    pd.testing.assert_frame_equal(
        drake_fmu.sweep(fmus["LinearGaussian"], jobs=1, **small),
        drake_fmu.sweep(fmus["LinearGaussian"], client=client, **small),
        check_exact=True,
    )


@pytest.mark.parametrize(
    "kw, message",
    [
        (dict(grid={"corr": (0.0, 1.0, 3)}), "variable 'corr': no such variable"),
        (dict(grid={"cor": "0:1"}), "--grid 'cor=0:1': expected NAME=LO:HI:N"),
        (dict(sample={"cor": ("beta", 1, 2)}), "unknown distribution 'beta'"),
        (dict(grid={"cor": (0, 1, 3)}, outputs=["height"]), "--outputs 'height'"),
        (dict(grid={"cor": (0, 1, 3)}, reduce="median"), "expected final, max, min or mean"),
        (dict(samples=0), "samples 0"),
    ],
)
def test_bad_sweeps_raise_before_any_run(fmus, client, kw, message):
    for where in (dict(jobs=1), dict(client=client)):
        with pytest.raises(drake_fmu.DrakeError, match=message.replace("(", r"\(").replace(")", r"\)")):
            drake_fmu.sweep(fmus["BouncingBall"], **kw, **where)
