"""The shipped examples run (with small settings) and write what they say."""

import json
import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLES = ROOT / "python" / "examples"


def run(script, *args, cwd):
    r = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)],
                       capture_output=True, text=True, cwd=cwd, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_the_sweep_and_plot_example(tmp_path):
    pytest.importorskip("matplotlib")
    out = run("sweep_plot.py", "--out", tmp_path / "r.png", "--points", 3, cwd=tmp_path)
    assert (tmp_path / "r.png").stat().st_size > 1000
    assert "3 of 3 runs ok" in out


def test_training_and_the_baselines(tmp_path):
    pytest.importorskip("gymnasium")
    pytest.importorskip("matplotlib")
    run("train_cem.py", "--generations", 2, "--population", 4, "--corridors", 1,
        "--time-limit-s", 2, "--out", tmp_path / "p.npz", "--curve", tmp_path / "c.csv", cwd=EXAMPLES)
    assert len((tmp_path / "c.csv").read_text().splitlines()) == 3
    out = run("baselines.py", "--corridors", 2, "--time-limit-s", 15, "--policy", tmp_path / "p.npz",
              "--curve", tmp_path / "c.csv", "--out", tmp_path / "b.json", "--plot", tmp_path / "lc.png",
              cwd=EXAMPLES)
    table = json.loads((tmp_path / "b.json").read_text())
    assert [r["corridors"] for r in table["rows"]] == [2, 2]
    assert "expert" in out and (tmp_path / "lc.png").stat().st_size > 1000


def test_the_baselines_table_in_the_docs_is_the_committed_data():
    pytest.importorskip("gymnasium")
    sys.path.insert(0, str(EXAMPLES))
    try:
        from baselines import END, MARK, render_table
    finally:
        sys.path.remove(str(EXAMPLES))
    meta = json.loads((ROOT / "docs" / "data" / "baselines.json").read_text())
    doc = (ROOT / "docs" / "PYTHON.md").read_text()
    block = doc[doc.index(MARK) + len(MARK):doc.index(END)].strip()
    assert block == render_table(meta), "regenerate with the command docs/PYTHON.md gives"
    # The check would see a changed figure.
    meta["rows"][0]["success_rate"] -= 0.01
    assert render_table(meta) != block
    # The expert is the optimiser's drive, and it is measured on the 100 corridors.
    assert [r["corridors"] for r in meta["rows"]] == [100, 100]


def test_the_speed_table_in_the_docs_is_the_committed_data():
    sys.path.insert(0, str(ROOT / "benches"))
    try:
        from python import END, MARK, render_table
    finally:
        sys.path.remove(str(ROOT / "benches"))
    meta = json.loads((ROOT / "docs" / "data" / "python-bench.json").read_text())
    doc = (ROOT / "docs" / "PYTHON.md").read_text()
    block = doc[doc.index(MARK) + len(MARK):doc.index(END)].strip()
    assert block == render_table(meta), "regenerate with the command docs/PYTHON.md gives"
    meta["rows"][0]["value"] += " "
    assert render_table(meta) != block
