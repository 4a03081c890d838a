"""ameoba from Python: scenes, runs and their trajectories as numpy arrays.

The same numbers as the command line: a scene read here and run gives the summary
`ameoba run --json` prints, float for float.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _ameoba
from ._ameoba import Error, MapError, SceneError, SimulationError, __version__, read_rrd

__all__ = [
    "Error",
    "MapError",
    "Run",
    "Scene",
    "SceneError",
    "SimulationError",
    "Sweep",
    "__version__",
    "check",
    "design",
    "optimize",
    "reach",
    "read_rrd",
    "route",
    "steady",
    "sweep",
]


class Scene:
    """A scene file, or TOML text, with `set` overrides applied as `--set` applies them."""

    __slots__ = ("_inner",)

    def __init__(self, inner: _ameoba.Scene) -> None:
        self._inner = inner

    @classmethod
    def load(cls, path: str | "os.PathLike[str]") -> "Scene":
        """Reads a scene file; raises SceneError with the command line's message."""
        return cls(_ameoba.Scene.load(str(path)))

    @classmethod
    def from_toml(cls, text: str, name: str = "<scene>") -> "Scene":
        """A scene from TOML text; `name` stands for its file in messages."""
        return cls(_ameoba.Scene.from_toml(text, name))

    def set(self, path: str, value: Any) -> "Scene":
        """A copy with `path = value` set, exactly as `--set path=value`: the path and the
        value's type are checked here, the ranges when the scene runs with every `set`
        applied (as the command line checks its `--set` flags together)."""
        if isinstance(value, bool):
            value = "true" if value else "false"
        return Scene(self._inner.set(path, str(value)))

    def to_toml(self) -> str:
        """The scene, overrides applied, as TOML (angles in radians)."""
        return self._inner.to_toml()

    @property
    def path(self) -> str:
        return str(self._inner.path)

    def run(self) -> "Run":
        """Compiles and simulates the scene (the GIL released while it runs; Ctrl-C stops
        it with KeyboardInterrupt)."""
        summary, cols = self._inner._run()
        return Run(summary=json.loads(summary), trajectory=cols, scene=self)

    def __repr__(self) -> str:
        return f"Scene({self.path!r})"


@dataclass(frozen=True)
class Run:
    """A finished run: its summary (as `ameoba run --json` prints it) and its trajectory
    (numpy columns, one value per recorded sample: time, beta, each body's pose and
    velocity, the belt speeds, and the energy ledger's terms so far)."""

    summary: dict[str, Any]
    trajectory: dict[str, np.ndarray] = field(repr=False)
    scene: Scene = field(repr=False)

    def save_rrd(self, path: str | "os.PathLike[str]", log_hz: float = 50.0) -> None:
        """Writes the recording `ameoba run --rrd PATH` writes. The scene is simulated
        again with the recorder watching (runs are deterministic); the new summary is
        checked against this one."""
        summary, _ = self.scene._inner._run(str(path), log_hz)
        if json.loads(summary) != self.summary:
            raise Error(f"{path}: the recorded run differs from this one (the scene or its files changed)")


_DEFAULT_METRICS = ["turn.radius_m", "turn.omega_rad_s", "turn.power_w", "energy.electrical_j"]


def _column(cells: list[str]) -> np.ndarray:
    """A CSV column as numbers where every non-empty cell is one (empty: NaN), as bools
    where every cell is true/false, otherwise as strings."""
    if cells and all(c in ("true", "false") for c in cells):
        return np.array([c == "true" for c in cells])
    try:
        return np.array([float(c) if c != "" else np.nan for c in cells], dtype=np.float64)
    except ValueError:
        return np.array(cells, dtype=object)


@dataclass(frozen=True)
class Sweep:
    """A finished sweep: one row per grid point, in grid order, as `ameoba sweep`'s CSV."""

    columns: dict[str, np.ndarray]
    csv: str = field(repr=False)

    def __len__(self) -> int:
        return len(self.columns["run"])

    def to_pandas(self):
        """The rows as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.columns)

    def to_csv(self, path: str | "os.PathLike[str]" | None = None) -> str:
        """The CSV text `ameoba sweep` writes; written to `path` when given."""
        if path is not None:
            with open(path, "w", encoding="utf-8") as f:
                f.write(self.csv)
        return self.csv


def sweep(
    scene: Scene,
    axes: dict[str, list[Any]],
    metrics: list[str] | None = None,
    threads: int | None = None,
) -> Sweep:
    """Runs `scene` at every point of the grid `axes` ({field: values}, the first axis
    slowest), keeping the summary `metrics` (dotted paths; default: the turn's radius,
    rate and power and the motor energy), on `threads` threads (default: every core).
    The rows are those of `ameoba sweep` with the same base scene, axes and metrics."""
    header, cells, text = _ameoba._sweep(
        scene._inner, list(axes.items()), list(metrics or _DEFAULT_METRICS), threads
    )
    cols = {name: _column([row[k] for row in cells]) for k, name in enumerate(header)}
    cols["run"] = cols["run"].astype(np.int64)
    for name in ("status", "error"):
        cols[name] = np.array([row[header.index(name)] for row in cells], dtype=object)
    return Sweep(columns=cols, csv=text)


def _flags(options: dict[str, Any]) -> list[str]:
    """Keyword arguments as the command line's flags: `v_t=1` is `--v-t 1`, `True` a bare
    flag, `False` and `None` no flag, a list one flag per item."""
    out: list[str] = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            out.append(flag)
        elif value is False or value is None:
            continue
        elif isinstance(value, (list, tuple)):
            for v in value:
                out += [flag, str(v)]
        else:
            out += [flag, str(value)]
    return out


def _cli(*args: str) -> dict[str, Any]:
    return json.loads(_ameoba._cli_json(list(args)))


def optimize(b1: float, alpha: str | float, b2: float | None = None, **options: Any) -> dict[str, Any]:
    """The energy-optimal turn through a corner: what `ameoba optimize --b1 B1 --b2 B2
    --alpha ALPHA --json` prints (every candidate, the best). Options are the command's
    flags (`robot="paper-sim"`, `v_t=0.5`, `betas="0.3pi:0.7pi:0.1pi"`, `refine=0`,
    `fold="driving"`, `ground="lumped"`, `tuning=[...]`)."""
    return _cli("optimize", *_flags({"b1": b1, "b2": b2, "alpha": alpha, **options}))


def steady(scene: "Scene | str | os.PathLike[str]", solve_only: bool = False) -> dict[str, Any]:
    """The independent steady-state solution beside the simulation's steady turn: what
    `ameoba steady SCENE --json` prints (`--solve-only`: the solver alone). A Scene's
    `set` overrides are passed as `--set`; it must come from a file."""
    if isinstance(scene, Scene):
        path, sets = scene.path, scene._inner.overrides
    else:
        path, sets = str(scene), []
    return _cli("steady", path, *_flags({"set": sets, "solve_only": solve_only}))


def check(*paths: "str | os.PathLike[str]", **options: Any) -> dict[str, Any]:
    """Scenes run and their `[expect]` tables judged: the report `ameoba check PATHS
    --json FILE` writes (cases with their status, failures, times). Options are the
    command's flags (`threads=2`, `filter="route"`, `timeout_s=60`, `rrd_dir="out"`)."""
    return _cli("check", *map(str, paths), "--quiet", *_flags(options))


def _pose(p: Any) -> str:
    return p if isinstance(p, str) else ",".join(str(v) for v in p)


def _scene_args(scene: "Scene | str | os.PathLike[str]") -> list[str]:
    if isinstance(scene, Scene):
        return [scene.path, *_flags({"set": scene._inner.overrides})]
    return [str(scene)]


def route(
    scene: "Scene | str | os.PathLike[str]",
    start: Any,
    goal: Any,
    out: "str | os.PathLike[str]" = "route.toml",
    **options: Any,
) -> dict[str, Any]:
    """A route through the scene's occupancy map from `start` ((x, y) or (x, y, heading);
    a heading may be a string such as "pi/2") to `goal` (x, y): planned, its corners'
    turns optimised, written to `out` as a scene and driven against the map's walls.
    Returns what `ameoba route --json` prints: the routes tried with their corners, the
    drive, `reached` and why not. Options are the command's flags (`quick=True`,
    `png="route.png"`, `rrd="route.rrd"`)."""
    return _cli("route", *_scene_args(scene), "--start", _pose(start), "--goal", _pose(goal),
                "--out", str(out), *_flags(options))


def reach(scene: "Scene | str | os.PathLike[str]", start: Any, **options: Any) -> dict[str, Any]:
    """Where the robot reaches on the scene's map from `start` (x, y, heading), with a
    fixed footprint and by folding: what `ameoba reach --json` prints. Options are the
    command's flags (`png="reach.png"`)."""
    return _cli("reach", *_scene_args(scene), "--start", _pose(start), *_flags(options))


def design(study: "str | os.PathLike[str]", out: "str | os.PathLike[str]", **options: Any) -> dict[str, Any]:
    """A design study run into the directory `out`, as `ameoba design STUDY --out OUT`
    runs it (its evaluation cache there reused). Returns the counts, the base robot's
    place, the files written, and `front`: the columns of the front.csv it wrote (one
    row per front member, then the base). Options are the command's flags
    (`threads=2`, `sample=64`)."""
    r = _cli("design", str(study), "--out", str(out), *_flags(options))
    import csv

    with open(os.path.join(str(out), "front.csv"), newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    r["front_table"] = {name: _column([row[k] for row in body]) for k, name in enumerate(header)}
    r["front_table"]["design"] = np.array([row[0] for row in body], dtype=object)
    return r
