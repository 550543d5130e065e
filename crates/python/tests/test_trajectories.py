"""Trajectories, Lyapunov exponents, initial conditions and ensembles from Python against
the command line: the same tables and JSON objects (bitwise for the numbers), the same
one-line errors naming the argument, and thread counts 1 and 2 giving identical tables."""

import json
import math

import numpy as np
import pyarrow as pa
import pytest

import kirchhoff
from test_kirchhoff import assert_tables_equal, read_parquet

# a short ensemble: two caption members, a family of three, and one whose targets
# cannot be reached (a failed row)
ENSEMBLE_SPEC = """
name = "py-ens"
t_end = 20.0
rtol = 1e-10
samples = 201
lyapunov = true
lyapunov_t_end = 30.0

[targets]
p_dot_p = 446.3902
energy = 85.6795
l_dot_p = 0.0

[[member]]
label = "dark grey"
p = "0,-?,0"
l = "+?,0,0.02"

[[member]]
label = "black (upper signs)"
p_dir = "-11.4025,-11.4025,-13.6511"
l_dir = "-1,1,0"

[[member]]
label = "family"
p = "-?,0,0"
l = "0,+?,0"
vary = "l_c"
grid = { linspace = [0.1, 1.1, 3] }

[[member]]
label = "unreachable"
p = "-?,0,0"
l = "0,+?,0"
targets = { energy = 1.0 }
"""


# ---- trajectories ----


@pytest.mark.parametrize(
    "cli_args, kwargs",
    [
        (
            ["--p", "1,0,0.1", "--l", "0.2,0,1", "--t-end", 10, "--samples", 101, "--rtol", 1e-11],
            dict(p=[1.0, 0.0, 0.1], l=np.array([0.2, 0.0, 1.0]), t_end=10.0, samples=101, rtol=1e-11),
        ),
        (
            ["--figure", "tcflipreg", "--t-end", 50, "--samples", 501, "--body-frame"],
            dict(figure="tcflipreg", t_end=50.0, samples=501, body_frame=True),
        ),
    ],
)
def test_trajectory_equals_cli(cli, tmp_path, cli_args, kwargs):
    out = tmp_path / "t.parquet"
    cli("trajectory", *cli_args, "--out", out)
    want = read_parquet(out)
    got = kirchhoff.trajectory(kirchhoff.Body(), **kwargs)
    assert_tables_equal(pa.table(got), want)
    meta = got.metadata
    assert json.loads(meta["max_relative_drift"])["energy"] < 1e-9
    if "figure" in kwargs:
        assert meta["figure"] == "tcflipreg" and "q_w" in got.column_names
    # the invariants are conserved to a small multiple of the tolerance (relative)
    t = pa.table(got)
    e = t.column("energy").to_numpy()
    assert np.max(np.abs(e / e[0] - 1)) < 100 * kwargs.get("rtol", 1e-12)


def test_trajectory_of_a_body_from_tensors():
    body = kirchhoff.Body.from_tensors([2.0, 3.0, 4.0], [0.5, 0.6, 0.7])
    t = pa.table(kirchhoff.trajectory(body, [1.0, 0.0, 0.0], [0.0, 0.0, 0.0], 1.0, samples=3))
    # steady translation along a: P, L constant; E = P·P/(2 M_a)
    assert t.column("p_a").to_pylist() == [1.0, 1.0, 1.0]
    assert t.column("energy").to_pylist() == [0.25] * 3


def test_trajectory_errors():
    body = kirchhoff.Body()
    cases = [
        (dict(p=[1, 0], l=[0, 0, 1], t_end=1.0), r"^p: expected 3 numbers"),
        (dict(p=[1, 0, math.nan], l=[0, 0, 1], t_end=1.0), r"^p: NaN is not finite"),
        (dict(p=[0, 0, 0], l=[0, 0, 0], t_end=1.0), r"^p, l: the initial condition is all zero"),
        (dict(p=[1, 0, 0], t_end=1.0), r"^l: missing \(give p and l, or figure\)"),
        (dict(t_end=1.0), r"^p, l: give an initial condition"),
        (dict(figure="nosuch", t_end=1.0), r"^figure: unknown figure 'nosuch'; the captions have: "),
        (dict(figure="tcflipreg", p=[1, 0, 0], t_end=1.0), r"^figure: give figure or p and l, not both"),
        (dict(p=[1e200, 0, 0], l=[1e200, 0, 0], t_end=1.0), r"^p, l: P = \(1e200, .*overflow"),
        (dict(p=[1, 0, 0], l=[0, 0, 1]), r"^t_end: missing \(the end time, > 0\)"),
        (dict(p=[1, 0, 0], l=[0, 0, 1], t_end=-2.0), r"^t_end: must be a finite number > 0, got -2$"),
        (dict(p=[1, 0, 0], l=[0, 0, 1], t_end=1.0, rtol=1e-20), r"^rtol: must be between 1e-14 and 1e-3, got 1e-20$"),
        (dict(p=[1, 0, 0], l=[0, 0, 1], t_end=1.0, samples=1), r"^samples: must be at least 2, got 1$"),
        (dict(p=[1, 0, 0], l=[0, 0, 1], t_end=1.0, samples=10**13), r"^samples: "),
    ]
    for kwargs, message in cases:
        with pytest.raises(ValueError, match=message):
            kirchhoff.trajectory(body, **kwargs)


# ---- Lyapunov exponents ----


def test_lyapunov_equals_cli(cli):
    want = json.loads(cli("lyapunov", "--figure", "tcflipchao", "--t-end", 200, "--interval", 0.5, "--json"))
    res = kirchhoff.lyapunov(kirchhoff.Body(), figure="tcflipchao", t_end=200.0, interval=0.5)
    got = res.to_dict()
    assert sorted(got) == sorted(want)
    for key in want:
        if key != "seconds":  # wall time
            assert got[key] == want[key], key
    assert res.lambda_max == want["lambda_max"] and res.steps == want["steps"]
    assert res.figure == "tcflipchao" and res.initial_state == want["initial_state"]["p"] + want["initial_state"]["l"]
    # the running estimate: one row per renormalisation, ending at lambda_max
    run = pa.table(res.running)
    assert run.num_rows == 400 and run.column("t").to_pylist()[-1] == 200.0
    assert run.column("lambda").to_pylist()[-1] == res.lambda_max
    # p, l given as numbers: the same run as the preset
    x = res.initial_state
    again = kirchhoff.lyapunov(kirchhoff.Body(), x[:3], x[3:], 200.0, interval=0.5)
    assert again.lambda_max == res.lambda_max and again.figure is None


def test_lyapunov_errors():
    body = kirchhoff.Body()
    with pytest.raises(ValueError, match=r"^interval: 1e-7 gives more than 1e8 renormalisations over t_end = 100$"):
        kirchhoff.lyapunov(body, figure="tcflipreg", t_end=100.0, interval=1e-7)
    with pytest.raises(ValueError, match=r"^interval: must be a finite number > 0, got 0$"):
        kirchhoff.lyapunov(body, figure="tcflipreg", t_end=100.0, interval=0.0)
    with pytest.raises(ValueError, match=r"^t_end: missing"):
        kirchhoff.lyapunov(body, figure="tcflipreg")


# ---- initial conditions on the manifold ----


def test_solve_ic_equals_cli(cli):
    # Figure zone7fol, dark grey (README): P_b = -21.12795, L_a = 2.91334
    want = json.loads(
        cli("ic", "--pp", 446.3902, "--energy", 85.6795, "--lp", 0, "--p", "0,-?,0", "--l", "+?,0,0.02")
    )
    got = kirchhoff.solve_ic(
        kirchhoff.Body(), p=[0, "-?", 0], l=["+?", 0, 0.02], p_dot_p=446.3902, energy=85.6795, l_dot_p=0.0
    )
    assert got == want
    (sol,) = got["solutions"]
    assert abs(sol["p"][1] + 21.1279) < 0.5e-4 and abs(sol["l"][0] - 2.9133) < 0.5e-4
    # the solution is on the manifold: the trajectory from it has the targets' invariants
    t = pa.table(kirchhoff.trajectory(kirchhoff.Body(), sol["p"], sol["l"], 1.0, samples=2))
    assert math.isclose(t.column("p_dot_p")[0].as_py(), 446.3902, rel_tol=1e-13)
    assert math.isclose(t.column("energy")[0].as_py(), 85.6795, rel_tol=1e-13)
    # the command line's text for the slots, and directions
    assert kirchhoff.solve_ic(kirchhoff.Body(), p="0,-?,0", l="+?,0,0.02", p_dot_p=446.3902, energy=85.6795) == (
        json.loads(cli("ic", "--pp", 446.3902, "--energy", 85.6795, "--p", "0,-?,0", "--l", "+?,0,0.02"))
    )
    want = json.loads(cli("ic", "--pp", 4, "--energy", 1.5, "--p-dir", "1,1,0", "--l-dir", "0,0,1"))
    assert kirchhoff.solve_ic(kirchhoff.Body(), p_dir=[1, 1, 0], l_dir=(0, 0, 1), p_dot_p=4.0, energy=1.5) == want


def test_solve_ic_errors():
    body = kirchhoff.Body()
    with pytest.raises(ValueError, match=r"^energy: no solution: E = 1 cannot be reached"):
        kirchhoff.solve_ic(body, p="-?,0,0", l="0,+?,0", p_dot_p=446.3902, energy=1.0)
    with pytest.raises(ValueError, match=r"^p\[1\]: 'x' is neither a number nor \?, \+\?, -\?$"):
        kirchhoff.solve_ic(body, p=[0, "x", 1], p_dot_p=1.0)
    with pytest.raises(ValueError, match=r"^p\[2\]: NaN is not finite$"):
        kirchhoff.solve_ic(body, p=[0, "?", math.nan], p_dot_p=1.0)
    with pytest.raises(ValueError, match=r"^p: 'x' is neither a number nor \?, \+\?, -\? \(in '0,x,1'\)"):
        kirchhoff.solve_ic(body, p="0,x,1", p_dot_p=1.0)
    with pytest.raises(ValueError, match=r"^l: expected 3 entries"):
        kirchhoff.solve_ic(body, l=[0, "?"], p_dot_p=1.0)
    with pytest.raises(ValueError, match=r"^p, l: no unknown"):
        kirchhoff.solve_ic(body, p=[1, 0, 0], energy=1.0)
    with pytest.raises(ValueError, match=r"^p_dot_p, energy, l_dot_p: give at least one target"):
        kirchhoff.solve_ic(body, p="?,0,0")
    with pytest.raises(ValueError, match=r"^l_dot_p: inf is not finite"):
        kirchhoff.solve_ic(body, p="?,0,0", l_dot_p=math.inf)
    with pytest.raises(ValueError, match=r"^p_dir: the direction is zero"):
        kirchhoff.solve_ic(body, p_dir=[0, 0, 0], energy=1.0)
    with pytest.raises(ValueError, match=r"^p_dir: give p or p_dir, not both"):
        kirchhoff.solve_ic(body, p="?,0,0", p_dir=[1, 0, 0], energy=1.0)


# ---- ensembles ----


def test_ensemble_equals_cli_and_threads_agree(cli, tmp_path):
    spec = tmp_path / "ens.toml"
    spec.write_text(ENSEMBLE_SPEC)
    cli("ensemble", spec, "--out", tmp_path / "out", "--plot-format", "none")
    want = read_parquet(tmp_path / "out/py-ens.parquet")
    one = kirchhoff.ensemble(str(spec), threads=1)
    assert_tables_equal(pa.table(one), want)
    two = kirchhoff.ensemble(kirchhoff.EnsembleSpec(ENSEMBLE_SPEC, name=str(spec)), threads=2)
    assert_tables_equal(pa.table(two), pa.table(one))
    t = pa.table(one)
    assert t.num_rows == 5 * 201 + 1
    assert t.column("status").to_pylist().count("failed") == 1
    members = json.loads(one.metadata["members"])
    assert [m["label"] for m in members][-1] == "unreachable" and members[-1]["error"]


def test_ensemble_errors(tmp_path):
    with pytest.raises(ValueError, match=r"^e\.toml:\d+:\d+: key `t_end`: must be finite and > 0, got -1"):
        kirchhoff.EnsembleSpec('t_end = -1.0\n[[member]]\np = "?,0,0"\n', name="e.toml")
    with pytest.raises(ValueError, match=r"^e\.toml:\d+:\d+: key `member\[0\]\.vary`: unknown component 'q_x'"):
        kirchhoff.ensemble(kirchhoff.EnsembleSpec('t_end = 1.0\n[[member]]\np = "?,0,0"\nvary = "q_x"\ngrid = { values = [1.0] }\n', name="e.toml"))
    with pytest.raises(ValueError, match=r"^spec: expected a kirchhoff\.EnsembleSpec or a path"):
        kirchhoff.ensemble(3)
    with pytest.raises(ValueError, match=r"cannot read '.*missing\.toml'"):
        kirchhoff.ensemble(tmp_path / "missing.toml")


def test_ctrl_c_stops_an_ensemble():
    # 20 000 members of ≈ 0.5 ms each on one thread: several seconds; Ctrl-C after 0.3 s
    # must end the call within a fraction of that (checked between members)
    import _thread
    import threading
    import time

    spec = kirchhoff.EnsembleSpec(
        't_end = 20.0\nsamples = 2\nlyapunov = false\n[targets]\np_dot_p = 4.0\nenergy = 1.5\n'
        '[[member]]\np = "+?,0,0"\nl = "0,0,+?"\nvary = "l_b"\ngrid = { linspace = [0.0, 0.5, 20000] }\n',
        name="long.toml",
    )
    timer = threading.Timer(0.3, _thread.interrupt_main)
    started = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        kirchhoff.ensemble(spec, threads=1)
    elapsed = time.perf_counter() - started
    timer.join()
    assert elapsed < 1.5, f"the ensemble ran on for {elapsed:.2f} s after Ctrl-C"
