"""ameoba from Python: scenes, runs and their trajectories as numpy arrays.

The same numbers as the command line: a scene read here and run gives the summary
`ameoba run --json` prints, float for float.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _ameoba
from ._ameoba import Error, MapError, SceneError, SimulationError, __version__

__all__ = ["Error", "MapError", "Run", "Scene", "SceneError", "SimulationError", "__version__"]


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
        """A copy with `path = value` set, exactly as `--set path=value`."""
        return Scene(self._inner.set(path, str(value)))

    def to_toml(self) -> str:
        """The scene, overrides applied, as TOML (angles in radians)."""
        return self._inner.to_toml()

    @property
    def path(self) -> str:
        return str(self._inner.path)

    def run(self) -> "Run":
        """Compiles and simulates the scene (the GIL released while it runs)."""
        summary, cols = self._inner._run()
        return Run(summary=json.loads(summary), trajectory=cols)

    def __repr__(self) -> str:
        return f"Scene({self.path!r})"


@dataclass(frozen=True)
class Run:
    """A finished run: its summary (as `ameoba run --json` prints it) and its trajectory
    (numpy columns, one value per recorded sample)."""

    summary: dict[str, Any]
    trajectory: dict[str, np.ndarray] = field(repr=False)
