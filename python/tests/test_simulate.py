"""drake_fmu.simulate against `drake simulate` (the same numbers) and fmpy (the same columns;
the same numbers in Co-Simulation, where both call fmi2DoStep on one grid), the package's
exceptions, export and LQR."""

import csv
import math
import zipfile

import numpy as np
import pytest

import drake_fmu
from conftest import run_drake


def read_cli_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    names = rows[0]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return names, data


@pytest.mark.parametrize(
    "model, fmi_type, start",
    [
        ("BouncingBall", "CoSimulation", {}),
        ("BouncingBall", "ModelExchange", {"cor": 0.7}),
        ("Pendulum", "CoSimulation", {"b": 0.3, "state.theta": 2.0}),
        ("Pendulum", "ModelExchange", {}),
    ],
)
def test_simulate_equals_drake_simulate(fmus, drake_bin, tmp_path, model, fmi_type, start):
    out = tmp_path / "cli.csv"
    iface = "cs" if fmi_type == "CoSimulation" else "me"
    args = ["simulate", fmus[model], "--stop-time", "3", "--interface", iface, "-o", out]
    for k, v in start.items():
        args += ["--start", f"{k}={v}"]
    r = run_drake(drake_bin, *args)
    assert r.returncode == 0, r.stderr
    names, data = read_cli_csv(out)
    res = drake_fmu.simulate(fmus[model], stop_time=3, start_values=start, fmi_type=fmi_type)
    assert list(res.dtype.names) == names
    assert res.shape == (data.shape[0],)
    for k, n in enumerate(names):
        # The CLI writes each number in its shortest round-trip form: the same bits.
        np.testing.assert_array_equal(res[n], data[:, k])


@pytest.mark.parametrize("model", ["BouncingBall", "Pendulum"])
def test_simulate_equals_fmpy_in_co_simulation(fmus, model):
    fmpy = pytest.importorskip("fmpy")
    ours = drake_fmu.simulate(fmus[model], stop_time=2.0, fmi_type="CoSimulation")
    theirs = fmpy.simulate_fmu(str(fmus[model]), stop_time=2.0, fmi_type="CoSimulation")
    assert ours.dtype.names == theirs.dtype.names
    assert ours.shape == theirs.shape
    for n in ours.dtype.names:
        # One FMU, one grid of doStep calls: only the communication times' rounding differs
        # (fmpy accumulates t += h), a few ulps.
        np.testing.assert_allclose(ours[n], theirs[n], rtol=1e-13, atol=1e-13)


def test_model_exchange_agrees_with_fmpy_to_the_tolerance_asked(fmus):
    fmpy = pytest.importorskip("fmpy")
    # The pendulum is smooth: both integrators (ours Dormand-Prince, fmpy's CVode) at
    # rtol 1e-8 are within 1e-5 of the true solution over 2 s.
    kw = dict(
        stop_time=2.0, output_interval=0.01, fmi_type="ModelExchange", relative_tolerance=1e-8
    )
    ours = drake_fmu.simulate(fmus["Pendulum"], **kw)
    theirs = fmpy.simulate_fmu(str(fmus["Pendulum"]), **kw)
    assert ours.dtype.names == theirs.dtype.names
    np.testing.assert_allclose(ours["time"], theirs["time"], atol=1e-12)
    np.testing.assert_allclose(ours["theta"], theirs["theta"], atol=1e-5)


def test_input_is_an_fmpy_structured_array(fmus, drake_bin, tmp_path):
    t = np.linspace(0.0, 2.0, 21)
    signal = np.array(list(zip(t, np.sin(3 * t))), dtype=[("time", "f8"), ("tau", "f8")])
    res = drake_fmu.simulate(fmus["Pendulum"], stop_time=2.0, input=signal)
    table = tmp_path / "u.csv"
    table.write_text("time,tau\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in signal))
    out = tmp_path / "cli.csv"
    r = run_drake(drake_bin, "simulate", fmus["Pendulum"], "--stop-time", "2", "--input", table, "-o", out)
    assert r.returncode == 0, r.stderr
    names, data = read_cli_csv(out)
    np.testing.assert_allclose(res["theta"], data[:, names.index("theta")], rtol=2e-15)
    free = drake_fmu.simulate(fmus["Pendulum"], stop_time=2.0)
    assert np.max(np.abs(free["theta"] - res["theta"])) > 1e-3  # the input acts


def test_output_selects_columns(fmus):
    res = drake_fmu.simulate(fmus["BouncingBall"], stop_time=1.0, output=["qdot"])
    assert res.dtype.names == ("time", "qdot")
    with pytest.raises(drake_fmu.DrakeError, match="output 'height': no result column"):
        drake_fmu.simulate(fmus["BouncingBall"], output=["height"])


def cli_error(drake_bin, *args):
    r = run_drake(drake_bin, *args)
    assert r.returncode == 1
    assert r.stderr.startswith("Error: "), r.stderr
    return r.stderr[len("Error: "):].strip()


def test_errors_are_drake_errors_with_the_clis_messages(fmus, drake_bin, tmp_path):
    bad = tmp_path / "Broken.fmu"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription fmiVersion='2.0'><oops")
    not_zip = tmp_path / "NotZip.fmu"
    not_zip.write_text("not a zip archive")
    cases = [
        ((bad,), {}, ("simulate", bad)),
        ((not_zip,), {}, ("simulate", not_zip)),
        ((tmp_path / "missing.fmu",), {}, ("simulate", tmp_path / "missing.fmu")),
        (
            (fmus["BouncingBall"],),
            {"start_values": {"corr": 0.5}},
            ("simulate", fmus["BouncingBall"], "--start", "corr=0.5"),
        ),
        (
            (fmus["BouncingBall"],),
            {"stop_time": -5.0},
            ("simulate", fmus["BouncingBall"], "--stop-time", "-5"),
        ),
    ]
    for args, kwargs, cli in cases:
        want = cli_error(drake_bin, *cli)
        with pytest.raises(drake_fmu.DrakeError) as e:
            drake_fmu.simulate(*args, **kwargs)
        assert str(e.value) == want
    assert "variable 'corr': no such variable" in cli_error(
        drake_bin, "simulate", fmus["BouncingBall"], "--start", "corr=0.5"
    )
    with pytest.raises(drake_fmu.DrakeError, match="fmi_type 'CS'"):
        drake_fmu.simulate(fmus["BouncingBall"], fmi_type="CS")


def test_a_model_opened_once_runs_again_with_the_same_result(fmus):
    m = drake_fmu.Model(fmus["Pendulum"])
    a = drake_fmu.simulate(m, stop_time=1.0, start_values={"b": 0.5})
    b = drake_fmu.simulate(m, stop_time=1.0, start_values={"b": 0.5})
    c = drake_fmu.simulate(m, stop_time=1.0)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_export_writes_fmus_that_simulate(tmp_path):
    written = drake_fmu.export(["SimpleCT"], tmp_path, fmi_version=(2, 3))
    assert sorted(p.relative_to(tmp_path).as_posix() for p in written) == [
        "SimpleCT.fmu",
        "fmi3/SimpleCT.fmu",
    ]
    a = drake_fmu.simulate(written[0], stop_time=1.0)
    b = drake_fmu.simulate(written[1], stop_time=1.0)
    np.testing.assert_allclose(a["y"], b["y"], rtol=1e-12)
    with pytest.raises(drake_fmu.DrakeError, match="NoSuchExample"):
        drake_fmu.export(["NoSuchExample"], tmp_path)


def test_lqr_of_the_double_integrator():
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    k, s = drake_fmu.lqr(a, b, np.eye(2), np.eye(1))
    np.testing.assert_allclose(k, [[1.0, math.sqrt(3.0)]], rtol=1e-12)
    # S solves the CARE: A'S + SA - S B R^-1 B' S + Q = 0.
    np.testing.assert_allclose(a.T @ s + s @ a - s @ b @ b.T @ s + np.eye(2), 0, atol=1e-12)
    with pytest.raises(drake_fmu.DrakeError):
        drake_fmu.lqr(a, np.zeros((2, 1)), np.eye(2), np.eye(1))


def test_linearize_and_fixed_point_of_the_pendulum(fmus):
    """theta'' = (tau - b theta' - m g l sin(theta)) / (m l^2), m = 1, l = 0.5, b = 0.1,
    g = 9.81: at the bottom A = [[0, 1], [-g/l, -b/(m l^2)]], B = [[0], [1/(m l^2)]]."""
    m, l, b, g = 1.0, 0.5, 0.1, 9.81
    lin = drake_fmu.linearize(fmus["Pendulum"], x=[0.0, 0.0])
    assert lin["states"] == ["state.theta", "state.thetadot"]
    np.testing.assert_allclose(lin["A"], [[0, 1], [-g / l, -b / (m * l * l)]], rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(lin["B"], [[0], [1 / (m * l * l)]], rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(lin["C"], np.eye(2), atol=1e-9)
    # Upright: the sign of the gravity term flips; another damping comes in through start_values.
    up = drake_fmu.linearize(fmus["Pendulum"], x=[math.pi, 0.0], start_values={"b": 0.3})
    np.testing.assert_allclose(up["A"], [[0, 1], [g / l, -0.3 / (m * l * l)]], rtol=1e-7, atol=1e-9)
    fp = drake_fmu.fixed_point(fmus["Pendulum"], x=[0.3, 0.1])
    np.testing.assert_allclose(fp["x"], [0.0, 0.0], atol=1e-9)
    assert fp["residual"] < 1e-9
    assert fp["states"] == ["state.theta", "state.thetadot"]
    with pytest.raises(
        drake_fmu.DrakeError,
        match=r"x has 1 values, the FMU has 2 continuous states \(state.theta, state.thetadot\)",
    ):
        drake_fmu.linearize(fmus["Pendulum"], x=[0.0])
