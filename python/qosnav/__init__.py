"""qosnav from Python: the command line's worlds, radio maps, plans and
simulations, with numpy arrays where the command line writes CSV.

Every function runs the code the ``qosnav`` binary runs and returns what it
prints or writes: ``World.radio_map`` the numbers of ``qosnav radio-map``,
``World.plan`` the object ``qosnav plan`` prints, ``World.simulate`` the file
``qosnav simulate --out`` writes (and ``--trace``'s columns). Errors are
:class:`QosnavError` and its subclasses with the command line's message.

>>> import qosnav
>>> world = qosnav.World.from_file("scenarios/paper.json")
>>> plan = world.plan("dp", (5.0, 5.0), (45.0, 45.0))
>>> plan["planner"], plan["slots"]
('dp', 166)
"""

from __future__ import annotations

import importlib
import io
import json
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from . import _qosnav
from ._errors import (
    PlanError,
    QosnavError,
    ScenarioError,
    SimulationError,
    UsageError,
)

__all__ = [
    "World",
    "QosnavError",
    "ScenarioError",
    "UsageError",
    "PlanError",
    "SimulationError",
    "__version__",
]

__version__: str = _qosnav.__version__


class World:
    """A scenario made concrete and checked, as ``qosnav validate`` checks it.

    Build one with :meth:`World.from_file` or :meth:`World.from_dict`.
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: _qosnav.World) -> None:
        self._inner = inner

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> World:
        """The world of the scenario file at ``path`` (JSON).

        Raises :class:`FileNotFoundError` when there is no such file and
        :class:`ScenarioError` when qosnav refuses it.
        """
        return cls(_qosnav.World.from_file(os.fspath(path)))

    @classmethod
    def from_dict(cls, scenario: Mapping[str, Any]) -> World:
        """The world of a scenario given as a dict, as its JSON file would
        hold it. Relative paths in it are taken from the current directory.
        """
        return cls(_qosnav.World.from_json(json.dumps(scenario)))

    @property
    def scenario(self) -> dict[str, Any]:
        """The validated scenario, every default spelt out."""
        parsed: dict[str, Any] = json.loads(self._inner.scenario_json())
        return parsed

    def radio_map(
        self, seed: int = 0, trial: int = 0, shadowing: bool = True
    ) -> dict[str, np.ndarray]:
        """Trial ``trial``'s radio map of a run seeded ``seed``, the very
        numbers of ``qosnav radio-map --seed S --trial K``.

        ``snr_db``, ``se_bps_hz`` (float64) and ``free`` (bool) have shape
        (ny, nx), the row index growing with +y; ``x_m`` (nx,) and ``y_m``
        (ny,) are the cell centres; ``serving_bs`` (uint32) is there with
        several base stations.
        """
        maps: dict[str, np.ndarray] = self._inner.radio_map(seed, trial, shadowing)
        return maps

    def estimate(self, seed: int = 0, trial: int = 0) -> dict[str, np.ndarray]:
        """``qosnav estimate --seed S --trial K``: the kriging estimate of
        trial ``trial``'s map from the scenario's ``radio.estimate``
        measurements, the very numbers of its CSV: ``snr_db`` (posterior
        mean), ``snr_std_db``, ``se_bps_hz`` and ``free`` of shape (ny, nx),
        and the centres ``x_m``, ``y_m``. The planners plan on this map.
        With ``radio.estimate.online`` it is what the proposed method's
        fleet learned by the end of the trial (the scenario's duration).
        """
        maps: dict[str, np.ndarray] = self._inner.estimate(seed, trial)
        return maps

    def plan(
        self,
        planner: str,
        start: Sequence[float],
        goal: Sequence[float],
        seed: int = 0,
        trial: int = 0,
        slack: float | None = None,
    ) -> dict[str, Any]:
        """One task as ``qosnav plan`` plans it (AGV 0 alone at t = 0, on
        trial ``trial``'s map): the object it prints, with ``cells`` the
        [x, y] centres of the trajectory's cells, one per slot.
        """
        text = self._inner.plan(
            planner, _point(start, "start"), _point(goal, "goal"), seed, trial, slack
        )
        result: dict[str, Any] = json.loads(text)
        return result

    def simulate(
        self,
        method: str,
        trials: int | None = None,
        seed: int = 0,
        duration_s: float | None = None,
        coordination: str | None = None,
        progress: bool = False,
        trace: bool = False,
    ) -> dict[str, Any]:
        """``qosnav simulate``: the dict its ``--out`` file holds, field for
        field. Unset arguments take the scenario's values, as the command's
        flags do (``coordination``: the scenario's ``fleet.coordination``).

        ``trace=True`` adds ``"trace"``: the columns of ``--trace`` as numpy
        arrays. ``progress=True`` shows a tqdm bar when tqdm is installed.
        Ctrl-C stops the run within about a second (the trials in flight
        end first) and raises :class:`KeyboardInterrupt`.
        """
        bar = _bar(progress, trials, method, self)
        update: Callable[[int], object] | None = None if bar is None else bar.update
        try:
            text, columns = self._inner.simulate(
                method, trials, seed, duration_s, coordination, trace, update
            )
        finally:
            if bar is not None:
                bar.close()
        summary: dict[str, Any] = json.loads(text)
        if columns is not None:
            summary["trace"] = columns
        return summary

    def with_radio_map(
        self,
        array: np.ndarray,
        center_m: Sequence[float],
        size_m: Sequence[float],
        cell_size_m: Sequence[float],
        quantity: str = "path_gain",
        tx: int | Sequence[int] | None = 0,
    ) -> World:
        """A new world whose radio map is ``array``, exactly as
        ``radio.import`` reads the same array from a ``.npy`` file: 2-D
        [cells_y, cells_x] or Sionna's 3-D [num_tx, cells_y, cells_x], of
        ``quantity`` ``path_gain``, ``rss_dbm`` or ``snr_db``; ``tx`` the
        transmitter (one per base station as a list; ``None`` with several
        stations takes transmitter k for station k).
        """
        buffer = io.BytesIO()
        np.save(buffer, np.asarray(array), allow_pickle=False)
        txs = None if tx is None else [int(tx)] if isinstance(tx, int) else [int(t) for t in tx]
        inner = self._inner.with_radio_array(
            buffer.getvalue(),
            _point(center_m, "center_m"),
            _point(size_m, "size_m"),
            _point(cell_size_m, "cell_size_m"),
            quantity,
            txs,
        )
        return World(inner)


def _point(p: Sequence[float], name: str) -> tuple[float, float]:
    """Two numbers, or a UsageError naming the argument."""
    try:
        x, y = p
        return float(x), float(y)
    except (TypeError, ValueError):
        raise UsageError(f"{name}: expected two numbers (x, y), got {p!r}") from None


def _bar(progress: bool, trials: int | None, method: str, world: World) -> Any:
    """A tqdm bar over the run's trials, when asked for and installed."""
    if not progress:
        return None
    try:
        # Imported by name: tqdm is optional and ships no type stubs.
        tqdm = importlib.import_module("tqdm.auto").tqdm
    except ImportError:
        return None
    total = trials if trials is not None else world.scenario["simulation"]["trials"]
    return tqdm(total=total, desc=method, unit="trial")
