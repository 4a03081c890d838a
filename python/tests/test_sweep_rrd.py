"""Sweeps equal the command line's CSV; recordings equal `ameoba run --rrd`'s; Ctrl-C
stops a run."""

import csv
import io
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import ameoba
from conftest import BIN, ROOT

FIG10 = ROOT / "scenes" / "sweeps" / "fig10.toml"
BASE = ROOT / "scenes" / "sweeps" / "base-steady-turn.toml"
METRICS = ["turn.radius_m", "turn.kinematic_r0_m", "turn.omega_rad_s", "turn.center_drift_m",
           "turn.power_w", "turn.energy_per_turn_j", "turn.slip_per_turn_j"]


def fig10_in_python(threads=None):
    # fig10.toml's [set] and axes, written in Python.
    scene = ameoba.Scene.load(BASE).set("robot.preset", "prototype").set("control.v_t_m_s", 1.0)
    return ameoba.sweep(scene, {"ground.model": ["patch", "lumped"],
                                "control.beta": ["9pi/10", "pi/2", 0.0]},
                        metrics=METRICS, threads=threads)


def test_a_sweep_gives_the_rows_of_the_cli_csv(tmp_path):
    out = tmp_path / "fig10.csv"
    r = subprocess.run([str(BIN), "sweep", str(FIG10), "--out", str(out), "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    cli = out.read_text()
    for threads in (1, 2):
        sw = fig10_in_python(threads)
        assert sw.to_csv() == cli, f"{threads} threads"
    # The numpy columns hold the CSV's numbers.
    rows = list(csv.DictReader(io.StringIO(cli)))
    assert len(sw) == len(rows) == 6
    for m in METRICS:
        assert np.array_equal(sw.columns[m], np.array([float(r[m]) for r in rows]))
    assert list(sw.columns["status"]) == [r["status"] for r in rows]
    assert list(sw.columns["control.beta"]) == [r["control.beta"] for r in rows]


def test_a_sweep_goes_to_pandas_when_it_is_installed():
    pd = pytest.importorskip("pandas")
    df = fig10_in_python().to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 6


def test_bad_sweeps_raise_with_the_field():
    scene = ameoba.Scene.load(BASE)
    with pytest.raises(ameoba.SceneError, match="metrics"):
        ameoba.sweep(scene, {"control.beta": [1.0]}, metrics=["turn.no_such_field"])
    with pytest.raises(ameoba.SceneError, match="values"):
        ameoba.sweep(scene, {"control.beta": []})
    with pytest.raises(ameoba.SceneError, match="threads"):
        ameoba.sweep(scene, {"control.beta": [1.0]}, threads=0)


def test_save_rrd_writes_the_recording_the_cli_writes(tmp_path):
    scene_path = ROOT / "scenes" / "prototype-fold-turn-unfold.toml"
    run = ameoba.Scene.load(scene_path).set("sim.duration_s", 4).set("measure.fit_to_s", 4).run()
    mine = tmp_path / "py.rrd"
    run.save_rrd(mine)
    cli = tmp_path / "cli.rrd"
    r = subprocess.run([str(BIN), "run", str(scene_path), "--rrd", str(cli),
                        "--set", "sim.duration_s=4", "--set", "measure.fit_to_s=4"],
                       capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr
    got, want = ameoba.read_rrd(mine), ameoba.read_rrd(cli)
    assert got == want
    # 4 s at 50 Hz: 200 frames and the initial state.
    assert got["/world/robot/link"] == 201
    assert sorted(os.listdir(tmp_path)) == ["cli.rrd", "py.rrd"], "no temporary files left"
    with pytest.raises(ameoba.Error, match="not a recording|No such file"):
        ameoba.read_rrd(tmp_path / "missing.rrd")


def test_the_trajectory_books_the_ledger_at_every_sample():
    run = ameoba.Scene.load(ROOT / "scenes" / "prototype-turn-half-pi.toml").run()
    t = run.trajectory
    e = run.summary["energy"]
    # The last sample's ledger is the summary's.
    assert t["electrical_j"][-1] == e["electrical_j"]
    assert t["slip_j"][-1] == e["slip_dissipated_j"]
    assert t["track_resistance_j"][-1] == e["track_resistance_j"]
    # Dissipation only grows.
    assert np.all(np.diff(t["slip_j"]) >= 0) and t["slip_j"][0] == 0.0


def long_scene():
    # 20000 simulated seconds (4 million steps: ten seconds or more of wall time).
    return (ameoba.Scene.load(ROOT / "scenes" / "prototype-turn-half-pi.toml")
            .set("sim.duration_s", 20000).set("sim.record_every", 1000))


def seconds_to_stop(work):
    """Sends SIGINT 0.3 s into `work()`, which must raise KeyboardInterrupt; returns the
    time from the signal to the raise."""
    sent = []

    def interrupt():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(0.3, interrupt)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        work()
    stopped = time.perf_counter()
    timer.join()
    assert sent
    return stopped - sent[0]


def test_ctrl_c_stops_a_run_soon_and_the_interpreter_goes_on():
    latency = seconds_to_stop(long_scene().run)
    assert latency < 2.0, latency
    # The stop request was cleared: the next run goes to its end.
    short = ameoba.Scene.load(ROOT / "scenes" / "prototype-turn-half-pi.toml").run()
    assert short.summary["sim"]["partial"] is False


def test_ctrl_c_stops_a_sweep_soon():
    # Four such runs on two threads.
    scene = long_scene()
    latency = seconds_to_stop(
        lambda: ameoba.sweep(scene, {"control.beta": ["0.4pi", "0.5pi", "0.6pi", "0.7pi"]}, threads=2))
    assert latency < 2.0, latency
