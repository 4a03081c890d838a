"""optimize, steady and check from Python: the JSON the command line prints or writes."""

import json
import subprocess

import pytest

import ameoba
from conftest import BIN, ROOT


def cli(*args):
    r = subprocess.run([str(BIN), *args], capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr
    return r.stdout


def test_optimize_is_the_cli_json():
    flags = {"betas": "0.5pi:0.7pi:0.1pi", "refine": 0}
    got = ameoba.optimize(0.65, "pi/2", **flags)
    want = json.loads(cli("optimize", "--b1", "0.65", "--alpha", "pi/2",
                          "--betas", "0.5pi:0.7pi:0.1pi", "--refine", "0", "--json"))
    assert got == want
    assert got["best"]["safe"] is True


def test_steady_is_the_cli_json():
    scene = ameoba.Scene.load(ROOT / "scenes" / "prototype-turn-half-pi.toml").set("control.beta", "0.6pi")
    want = json.loads(cli("steady", str(ROOT / "scenes" / "prototype-turn-half-pi.toml"),
                          "--set", "control.beta=0.6pi", "--json"))
    assert ameoba.steady(scene) == want
    assert ameoba.steady(scene, solve_only=True) == json.loads(cli(
        "steady", str(ROOT / "scenes" / "prototype-turn-half-pi.toml"), "--set", "control.beta=0.6pi",
        "--solve-only", "--json"))


def without_times(report):
    """The report with its wall times taken out (they differ from run to run)."""
    if isinstance(report, dict):
        return {k: without_times(v) for k, v in report.items() if not k.startswith("wall")}
    if isinstance(report, list):
        return [without_times(v) for v in report]
    return report


def test_check_is_the_report_the_cli_writes(tmp_path):
    paths = [str(ROOT / "scenes" / "regression" / n) for n in
             ("narrow-corridor-collides.toml", "paper-safe-but-collides.toml")]
    out = tmp_path / "report.json"
    cli("check", *paths, "--json", str(out), "--quiet")
    got = ameoba.check(*paths)
    assert without_times(got) == without_times(json.loads(out.read_text()))
    assert [c["status"] for c in got["cases"]] == ["passed", "passed"]


def test_their_errors_are_the_cli_messages():
    with pytest.raises(ameoba.SceneError, match=r"--b1: 0.1 m: allowed \[0.146, 100\] m"):
        ameoba.optimize(0.1, "pi/2")
    with pytest.raises(ameoba.SceneError, match="unexpected argument '--nonsense'"):
        ameoba.optimize(0.6, "pi/2", nonsense=3)
    with pytest.raises(ameoba.SceneError, match="no-such.toml"):
        ameoba.steady("no-such.toml")


def test_route_is_the_cli_json(tmp_path):
    scene = str(ROOT / "scenes" / "maps" / "office.toml")
    out = tmp_path / "route.toml"
    got = ameoba.route(scene, (2.4, 1.0, "pi/2"), (17.65, 9.0), out=out, quick=True)
    want = json.loads(cli("route", scene, "--start", "2.4,1.0,pi/2", "--goal", "17.65,9.0",
                          "--out", str(out), "--quick", "--json"))
    assert got == want
    assert got["reached"] is True and got["why"] is None
    assert got["drive"]["scene"] == str(out) and out.is_file()


def test_a_blocked_route_says_why(tmp_path):
    # The regression scene route-no-route.toml records this route: blocked at its first
    # corner, which has no safe turn.
    scene = str(ROOT / "scenes" / "maps" / "no-route.toml")
    got = ameoba.route(scene, "1.5,1.5,0", "6.0,3.0", out=tmp_path / "r.toml", quick=True)
    assert got["reached"] is False and got["why"]
    assert got["attempts"][-1]["corners"][0]["turn"] is None


def test_reach_is_the_cli_json():
    scene = str(ROOT / "scenes" / "maps" / "rubble.toml")
    got = ameoba.reach(scene, (1.3, 1.25, 0))
    assert got == json.loads(cli("reach", scene, "--start", "1.3,1.25,0", "--json"))
    assert got["folding_cells"] > got["fixed_cells"] > 0


def test_design_writes_what_the_cli_writes(tmp_path):
    study = str(ROOT / "scenes" / "design" / "prototype-corridors.toml")
    got = ameoba.design(study, tmp_path / "py", sample=2, threads=2)
    cli("design", study, "--out", str(tmp_path / "cli"), "--sample", "2", "--threads", "2")
    for name in ("front.csv",):
        assert (tmp_path / "py" / name).read_text() == (tmp_path / "cli" / name).read_text()
    assert list(got["front_table"]["design"])[-1] == "base"
    assert got["evaluated"] >= 2
