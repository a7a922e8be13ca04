"""The ispkit package against the command line: the same numbers, bit for
bit, the same messages, and the GIL released while it simulates."""

import json
import math
import os
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import ispkit
from conftest import read_csv

CB1 = "scenarios/cb1-pa.toml"
IDENT1 = "crates/ispkit-ident/data/ident1.csv"


def assert_same(a, b, what=""):
    """Two float sequences equal bit for bit, NaN where the other is NaN
    (the CSV text of a NaN carries no sign or payload)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    assert a.shape == b.shape, what
    nan = np.isnan(a)
    assert np.array_equal(nan, np.isnan(b)), what
    assert np.array_equal(a[~nan].view(np.uint64), b[~nan].view(np.uint64)), what


def without_seconds(v):
    if isinstance(v, dict):
        return {k: without_seconds(x) for k, x in v.items() if k != "seconds"}
    if isinstance(v, list):
        return [without_seconds(x) for x in v]
    return v


# --- Scenario -------------------------------------------------------------


def test_a_scenario_reads_and_sets_its_keys_by_path():
    s = ispkit.Scenario.load(CB1)
    assert s.name == "cb1-pa"
    b0 = s["controller.mrac.b0"]
    assert isinstance(b0, float)
    s["controller.mrac.b0"] = 0.5
    assert s["controller.mrac.b0"] == 0.5
    # An integer key takes an int; a table comes back as a dict.
    s["timing.substeps"] = 3
    assert s["timing.substeps"] == 3
    assert s["controller.mrac"]["b0"] == 0.5
    # The TOML written reads back to the same scenario.
    t = ispkit.Scenario.from_toml(s.to_toml(), base_dir="scenarios")
    assert t["controller.mrac.b0"] == 0.5
    assert t.to_toml() == s.to_toml()


def test_the_built_in_platform_is_the_shipped_file(repo):
    p = ispkit.Scenario.paper_platform()
    shipped = ispkit.Scenario.load(repo / "scenarios" / "paper-platform.toml")
    assert p.name == shipped.name
    assert p["controller.mrac.b0"] == shipped["controller.mrac.b0"]
    assert p["timing.ts"] == shipped["timing.ts"]


def test_an_invalid_value_is_refused_with_the_command_lines_message(tmp_path, ispkit_cli):
    s = ispkit.Scenario.load(CB1)
    before = s.to_toml()
    # Set on the object: refused naming the key, the scenario unchanged.
    with pytest.raises(ispkit.ScenarioError) as e:
        s["plant.inertia"] = -1.0
    assert "plant.inertia" in str(e.value)
    assert isinstance(e.value, ValueError)
    assert s.to_toml() == before
    # The same value in a file: the message is the command line's.
    path = tmp_path / "bad.toml"
    path.write_text(Path(CB1).read_text().replace("inertia = 0.05", "inertia = -1.0", 1))
    with pytest.raises(ispkit.ScenarioError) as e:
        ispkit.Scenario.load(path)
    assert "plant.inertia" in str(e.value)
    assert str(e.value).rstrip("\n") == ispkit_cli.error("scenario", "check", path)


def test_a_misspelled_key_is_refused_with_its_line(tmp_path, ispkit_cli):
    path = tmp_path / "typo.toml"
    path.write_text(Path(CB1).read_text().replace("duration =", "duratoin =", 1))
    with pytest.raises(ispkit.ScenarioError) as e:
        ispkit.Scenario.load(path)
    assert "duratoin" in str(e.value) and "line" in str(e.value)
    assert str(e.value).rstrip("\n") == ispkit_cli.error("run", path)


def test_an_unknown_key_path_names_the_keys_there():
    s = ispkit.Scenario.load(CB1)
    with pytest.raises(ispkit.ScenarioError, match="no key `mracc`"):
        s["controller.mracc.b0"]
    with pytest.raises(ispkit.ScenarioError, match="holds"):
        s["controller.mrac.b0"] = "big"
    with pytest.raises(TypeError):
        s["controller.mrac.b0"] = object()


# --- run, merge, simulate, sweep -----------------------------------------


def test_the_cb1_figure(ispkit_cli):
    r = ispkit.run(ispkit.Scenario.load(CB1))
    # The README's CB-1 PA-MRAC figure, to every printed digit.
    assert f"{r.isolation_percent:.4f}" == "3.2436"
    assert r.to_dict() == ispkit_cli.json("run", CB1, "--json")


def test_a_campaign_is_the_command_lines_bit_for_bit(ispkit_cli):
    s = ispkit.Scenario.load(CB1)
    r = ispkit.run(s, experiments=5, seed=7, threads=2)
    out = ispkit_cli.run("run", CB1, "--experiments", 5, "--seed", 7, "--json").stdout
    # The very text, and so every float's bits.
    assert r.to_json() + "\n" == out
    assert r.to_dict() == json.loads(out)
    assert r.experiments == json.loads(out)["experiments"]
    assert [e["seed"] for e in r.experiments] == [e["seed"] for e in json.loads(out)["experiments"]]
    mean = sum(e["isolation_percent"] for e in r.experiments) / 5
    assert math.isclose(r.isolation_percent, mean, rel_tol=1e-12)
    assert r.base_seed == 7 and r.total_experiments == 5 and r.shard == (0, 1)


def test_shards_merge_into_the_whole_campaign(ispkit_cli):
    s = ispkit.Scenario.load(CB1)
    whole = ispkit.run(s, experiments=6)
    parts = [ispkit.run(s, experiments=6, shard=(i, 3)) for i in range(3)]
    assert [p.shard for p in parts] == [(0, 3), (1, 3), (2, 3)]
    assert [e["index"] for e in parts[1].experiments] == [1, 4]
    merged = ispkit.merge(parts)
    assert merged.to_json() == whole.to_json()
    # A shard's JSON is the command line's shard's.
    assert parts[2].to_dict() == ispkit_cli.json("run", CB1, "--experiments", 6, "--shard", "2/3", "--json")
    with pytest.raises(ispkit.ScenarioError, match="missing"):
        ispkit.merge(parts[:2])
    with pytest.raises(ispkit.ScenarioError, match="--shard"):
        ispkit.run(s, experiments=6, shard=(3, 3))
    with pytest.raises(ispkit.ScenarioError, match="at least 1"):
        ispkit.run(s, experiments=0)


def test_simulate_returns_the_recorded_signals_of_run_out(tmp_path, ispkit_cli):
    s = ispkit.Scenario.load(CB1)
    sig = ispkit.simulate(s, experiment=1)
    out = tmp_path / "out"
    ispkit_cli.run("run", CB1, "--experiments", 2, "--out", out)
    csv = read_csv(out / "experiment-0001.csv")
    assert list(sig) == list(csv)
    for name, column in csv.items():
        assert isinstance(sig[name], np.ndarray) and sig[name].dtype == np.float64
        assert_same(sig[name], column, name)
    assert len(sig["t"]) == 12000


def test_a_sweep_is_the_command_lines(ispkit_cli):
    s = ispkit.Scenario.load(CB1)
    rows = ispkit.sweep(s, {"carrier.yaw.frequency_hz": [0.1, 0.3, 1.0]}, experiments=2)
    cli = ispkit_cli.json(
        "sweep", CB1, "--key", "carrier.yaw.frequency_hz", "--values", "0.1,0.3,1.0",
        "--experiments", 2, "--json",
    )
    assert len(rows) == 3
    for row, point in zip(rows, cli):
        assert row["carrier.yaw.frequency_hz"] == point["values"][0]
        for k in ("isolation_percent", "isolation_std", "rms_percent"):
            assert row[k] == point[k], k
    # A grid: the first key slowest, the values from a numpy array.
    grid = ispkit.sweep(
        s, {"controller.mrac.b0": np.array([0.5, 0.9]), "carrier.yaw.frequency_hz": (0.1, 0.3)},
        experiments=1,
    )
    assert [(r["controller.mrac.b0"], r["carrier.yaw.frequency_hz"]) for r in grid] == [
        (0.5, 0.1), (0.5, 0.3), (0.9, 0.1), (0.9, 0.3)]
    with pytest.raises(ispkit.ScenarioError, match="no key"):
        ispkit.sweep(s, {"carrier.yaw.frequencyhz": [0.1]})
    with pytest.raises(ispkit.ScenarioError, match="not a finite number"):
        ispkit.sweep(s, {"carrier.yaw.frequency_hz": [0.1, float("nan")]})
    with pytest.raises(TypeError):
        ispkit.sweep(s, {"carrier.yaw.frequency_hz": "fast"})


def test_zero_experiments_are_refused_not_made_one():
    s = ispkit.Scenario.load(CB1)
    with pytest.raises(ValueError, match="experiments must be at least 1"):
        ispkit.run(s, experiments=0)
    with pytest.raises(ValueError, match="experiments must be at least 1"):
        ispkit.sweep(s, {"carrier.yaw.frequency_hz": [0.1]}, experiments=0)


def test_a_sweep_as_a_data_frame():
    s = ispkit.Scenario.load(CB1)
    keys = {"controller.mrac.b0": [0.5, 1.0]}
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError):
            ispkit.sweep(s, keys, experiments=1, frame=True)
        return
    df = ispkit.sweep(s, keys, experiments=1, frame=True)
    rows = ispkit.sweep(s, keys, experiments=1)
    assert list(df.columns) == list(rows[0])
    assert df["isolation_percent"].tolist() == [r["isolation_percent"] for r in rows]


def test_a_result_reads_back_from_its_json(tmp_path, ispkit_cli):
    s = ispkit.Scenario.load(CB1)
    r = ispkit.run(s, experiments=2, shard=(1, 2))
    again = ispkit.RunResult.from_json(r.to_json())
    assert again.to_json() == r.to_json()
    # A shard written by the command line merges with one run here.
    out = tmp_path / "part0"
    ispkit_cli.run("run", CB1, "--experiments", 2, "--shard", "0/2", "--out", out)
    part0 = ispkit.RunResult.from_json((out / "summary.json").read_text())
    assert ispkit.merge([part0, r]).to_json() == ispkit.run(s, experiments=2).to_json()
    with pytest.raises(ispkit.DataError, match="not a campaign summary"):
        ispkit.RunResult.from_json("{}")
    c = s.copy()
    c["controller.mrac.b0"] = 0.25
    assert s["controller.mrac.b0"] != 0.25
    assert ispkit.Scenario.default().name == ispkit.Scenario.from_toml("").name


def test_a_campaign_releases_the_gil():
    s = ispkit.Scenario.load(CB1)
    inside = []

    def campaign():
        t0 = time.perf_counter()
        r = ispkit.run(s, experiments=40, threads=1)
        inside.append((t0, time.perf_counter(), r))

    t = threading.Thread(target=campaign)
    stamps = []
    t.start()
    # Pure Python work in this thread while the campaign runs in the other:
    # were the GIL held by the campaign, none of it could run inside the call.
    while t.is_alive():
        stamps.append(time.perf_counter())
    t.join()
    (t0, t1, r), = inside
    during = sum(t0 < x < t1 for x in stamps)
    assert t1 - t0 > 0.05 and during > 1000, (t1 - t0, during)
    assert len(r.experiments) == 40


def test_wrong_types_are_exceptions_not_crashes():
    with pytest.raises(TypeError):
        ispkit.run("scenarios/cb1-pa.toml")
    with pytest.raises(TypeError):
        ispkit.simulate(ispkit.Scenario.load(CB1), experiment="0")
    with pytest.raises(OverflowError):
        ispkit.simulate(ispkit.Scenario.load(CB1), experiment=-1)
    with pytest.raises(ispkit.ScenarioError):
        ispkit.Scenario.load("scenarios/no-such-file.toml")
    with pytest.raises(ispkit.ScenarioError):
        ispkit.Scenario.from_toml("this is not toml")


# --- identify -------------------------------------------------------------


def ident1():
    c = read_csv(IDENT1)
    return np.array(c["v"]), c["w"]  # an array and a list


def test_a_rigid_body_fit_is_the_command_lines(ispkit_cli):
    v, w = ident1()
    fit = ispkit.identify(
        model="rigid-body", input=v, output=w, ts=0.001, input_gain=0.6,
        friction="stribeck", objective="segmented", segment=50,
    )
    cli = ispkit_cli.json(
        "identify", "--model", "rigid-body", "--friction", "stribeck", "--input", "v",
        "--input-gain", 0.6, "--output", "w", "--ts", 0.001, "--objective", "segmented",
        "--segment", 50, IDENT1, "--json",
    )
    assert set(fit) == set(cli)
    assert without_seconds(fit) == without_seconds(cli)
    assert fit["rmse"] > 0 and fit["parameters"] and fit["ci95"]


def test_bounds_are_the_command_lines(ispkit_cli):
    v, w = ident1()
    fit = ispkit.identify(
        model="rigid-body", input=v, output=w, ts=0.001, input_gain=0.6,
        objective="one-step", bounds={"inertia": (1.7e-4, 3.5e-3)},
    )
    cli = ispkit_cli.json(
        "identify", "--model", "rigid-body", "--input", "v", "--input-gain", 0.6,
        "--output", "w", "--ts", 0.001, "--objective", "one-step",
        "--bounds", "inertia=1.7e-4:3.5e-3", IDENT1, "--json",
    )
    for key in ("parameters", "ci95", "rmse"):
        assert fit[key] == cli[key], key
    with pytest.raises(ispkit.FitError, match="no parameter `inertai`"):
        ispkit.identify(model="rigid-body", input=v, output=w, ts=0.001,
                        bounds={"inertai": (1e-4, 1e-3)})
    with pytest.raises(ispkit.FitError, match="friction"):
        ispkit.identify(model="rigid-body", input=v, output=w, ts=0.001, friction="lugre")


def test_a_nan_in_the_data_names_its_sample():
    v, w = ident1()
    v = v.copy()
    v[17] = np.nan
    with pytest.raises(ispkit.DataError) as e:
        ispkit.identify(model="rigid-body", input=v, output=w, ts=0.001)
    assert "sample 17" in str(e.value) and "not a finite number" in str(e.value)
    with pytest.raises(TypeError):
        ispkit.identify(model="rigid-body", input="v", output=w, ts=0.001)
    with pytest.raises(ispkit.DataError):
        ispkit.identify(model="rigid-body", input=v[:100], output=w, ts=0.001)


def test_the_first_order_fit_is_the_command_lines(ispkit_cli, tmp_path):
    s = ispkit.Scenario.load(CB1)
    sig = ispkit.simulate(s)
    u, w2 = sig["u"], sig["w2"]
    log = tmp_path / "log.csv"
    log.write_text("u,w2\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(u.tolist(), w2.tolist())))
    fit = ispkit.identify(model="first-order-pm", input=u, output=w2)
    cli = ispkit_cli.json("identify", "--model", "first-order-pm", "--input", "u",
                          "--output", "w2", log, "--json")
    assert without_seconds(fit) == without_seconds(cli)
    assert set(fit["parameters"]) >= {"b0", "s0"}


# --- Controller -------------------------------------------------------------


def test_the_controller_on_a_log_is_replay_controllers(tmp_path, ispkit_cli):
    s = ispkit.Scenario.load(CB1)
    out = tmp_path / "run"
    ispkit_cli.run("run", CB1, "--out", out)
    log = read_csv(out / "experiment-0000.csv")
    got = ispkit.Controller(s).run(log)
    ispkit_cli.run("replay", "controller", CB1, out / "experiment-0000.csv", "--out", tmp_path / "c.csv")
    want = read_csv(tmp_path / "c.csv")
    assert list(got) == list(want) == ["k", "v", "u", "ff", "w_obs", "s0", "fallback", "status"]
    for name in want:
        assert_same(got[name], want[name], name)


def test_steps_are_the_periods_of_a_run():
    s = ispkit.Scenario.load(CB1)
    sig = ispkit.simulate(s)
    # A run's recorded signals: what the controller measured, and the
    # observer's output it used.
    log = {k: sig[k][:300] for k in ("w1_gyro", "w2_hat", "w2a_hat", "theta2", "w_obs")}
    whole = ispkit.Controller(s).run(log)
    c = ispkit.Controller(s)
    for k in range(300):
        o = c.step(w1=log["w1_gyro"][k], w2=log["w2_hat"][k], theta2=log["theta2"][k],
                   w2A=log["w2a_hat"][k], w_obs=log["w_obs"][k])
        assert o["k"] == k
        for name in ("v", "u", "ff", "w_obs", "s0", "fallback"):
            assert_same([o[name]], [whole[name][k]], name)
        assert o["status"] == whole["status"][k]
    assert c.periods == 300
    # The controller closes the loop the simulation closed: its commands
    # are the run's own.
    assert_same(whole["v"], sig["v"][:300])
    assert_same(whole["s0"], sig["s0"][:300])
    c.reset()
    assert c.periods == 0
    again = c.run(log)
    assert_same(again["v"], whole["v"])
    with pytest.raises(ispkit.DataError, match="w2"):
        c.run({"w1": [0.0, 0.0], "theta2": [0.0, 0.0]})
    with pytest.raises(ispkit.DataError, match="equally long"):
        c.run({"w1": [0.0, 0.0], "w2": [0.0], "theta2": [0.0, 0.0]})
    with pytest.raises(TypeError):
        c.run({"w1": ["a", "b"], "w2": [0.0, 0.0], "theta2": [0.0, 0.0]})


# --- reproduce --------------------------------------------------------------


def test_reproduce_quick_is_the_command_lines(ispkit_cli, tmp_path):
    got = ispkit.reproduce(quick=True)
    # .ci/run has just run `reproduce --quick --json`: its output is reused.
    given = os.environ.get("ISPKIT_REPRODUCE_JSON")
    if given:
        want = json.loads(Path(given).read_text())
    else:
        want = ispkit_cli.json("reproduce", "--quick", "--json", "--out", tmp_path / "r")
    assert without_seconds(got) == without_seconds(want)
    assert len(got["rows"]["pa_mrac"]["experiments"]) == 3
