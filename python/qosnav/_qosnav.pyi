# Stubs of the extension module qosnav._qosnav (python/src/lib.rs). The
# public API is qosnav.World in __init__.py, which wraps this class.
from collections.abc import Callable
from typing import final

import numpy as np

__all__ = ["World", "__version__"]
__version__: str

# A Rust class: it cannot be subclassed.
@final
class World:
    @staticmethod
    def from_file(path: str) -> World: ...
    @staticmethod
    def from_json(text: str) -> World: ...
    def scenario_json(self) -> str: ...
    def with_radio_array(
        self,
        npy: bytes,
        center_m: tuple[float, float],
        size_m: tuple[float, float],
        cell_size_m: tuple[float, float],
        quantity: str,
        tx: list[int] | None,
    ) -> World: ...
    def radio_map(
        self, seed: int = 0, trial: int = 0, shadowing: bool = True
    ) -> dict[str, np.ndarray]: ...
    def estimate(self, seed: int = 0, trial: int = 0) -> dict[str, np.ndarray]: ...
    def plan(
        self,
        planner: str,
        start: tuple[float, float],
        goal: tuple[float, float],
        seed: int = 0,
        trial: int = 0,
        slack: float | None = None,
    ) -> str: ...
    def simulate(
        self,
        method: str,
        trials: int | None = None,
        seed: int = 0,
        duration_s: float | None = None,
        coordination: str | None = None,
        trace: bool = False,
        on_progress: Callable[[int], object] | None = None,
    ) -> tuple[str, dict[str, np.ndarray] | None]: ...
