"""Scenes from Python give the command line's numbers and errors."""

import json
import os
import pathlib
import subprocess

import pytest

import ameoba

from conftest import BIN, ROOT
SCENE = ROOT / "scenes" / "prototype-turn-half-pi.toml"


def cli_json(*args: str) -> dict:
    out = subprocess.run(
        [str(BIN), "run", *args, "--json"],
        capture_output=True, text=True,
    )
    # 1 is a failed expectation: a result, with its summary printed.
    assert out.returncode in (0, 1), out.stderr
    return json.loads(out.stdout)


def test_a_run_gives_the_summary_the_cli_prints_float_for_float():
    assert ameoba.Scene.load(SCENE).run().summary == cli_json(str(SCENE))


def test_set_is_the_cli_set():
    got = ameoba.Scene.load(SCENE).set("control.beta", "0.6pi").run().summary
    assert got == cli_json(str(SCENE), "--set", "control.beta=0.6pi")


def test_a_value_out_of_range_raises_the_cli_message():
    with pytest.raises(ameoba.SceneError) as e:
        ameoba.Scene.load(SCENE).set("control.beta", "7pi").run()
    text = str(e.value)
    assert "prototype-turn-half-pi.toml" in text and "field `control.beta`" in text and "outside" in text


def test_the_trajectory_is_numpy_columns_of_the_samples():
    r = ameoba.Scene.load(SCENE).run()
    t = r.trajectory["t_s"]
    assert t.dtype.name == "float64" and t[0] == 0.0
    assert t[-1] == r.summary["sim"]["duration_s"]
    assert all(len(v) == len(t) for v in r.trajectory.values())


def test_python_threads_run_scenes_concurrently_with_the_same_results():
    # The GIL is released while a scene runs: threads overlap (measured in
    # benches/python.py) and each gets the result it gets alone.
    from concurrent.futures import ThreadPoolExecutor

    scenes = [ameoba.Scene.load(SCENE).set("control.beta", f"{b}pi") for b in (0.4, 0.5, 0.6, 0.7)]
    alone = [s.run().summary for s in scenes]
    with ThreadPoolExecutor(max_workers=4) as pool:
        together = list(pool.map(lambda s: s.run().summary, scenes))
    assert together == alone
