"""The occupancy-timer grid of the "search around" task (Sec. IV-A): "a work area is divided
into small cells and a timer is set to each cell. The timer counts the elapsed time since
the area was last searched."
"""

from __future__ import annotations

import math

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point


class TimerGrid:
    """Cells of `cell` metres over the workspace, each counting the time since last seen.

    Sec. IV-A: "a work area is divided into small cells and a timer is set to each cell.
    The timer counts the elapsed time since the area was last searched". Nothing has been
    seen at the start, so every timer starts at +inf (older than any T_old), but where a
    map given beforehand says an area was searched (`searched_before`).
    """

    def __init__(self, size: tuple[float, float], cell: float) -> None:
        self.cell = cell
        self.nx = max(1, math.ceil(size[0] / cell - 1e-9))
        self.ny = max(1, math.ceil(size[1] / cell - 1e-9))
        self.age = np.full((self.nx, self.ny), np.inf)
        xs = (np.arange(self.nx) + 0.5) * cell
        ys = (np.arange(self.ny) + 0.5) * cell
        self.cx, self.cy = np.meshgrid(xs, ys, indexing="ij")

    def tick(self, dt: float) -> None:
        self.age += dt

    def observe(self, region: BaseGeometry) -> int:
        """Reset the cells whose centres lie in `region`; return how many were reset."""
        if region.is_empty:
            return 0
        x0, y0, x1, y1 = region.bounds
        i0, i1 = max(0, int(x0 / self.cell)), min(self.nx - 1, int(x1 / self.cell))
        j0, j1 = max(0, int(y0 / self.cell)), min(self.ny - 1, int(y1 / self.cell))
        if i1 < i0 or j1 < j0:
            return 0
        inside = shapely.contains_xy(region, self.cx[i0 : i1 + 1, j0 : j1 + 1],
                                     self.cy[i0 : i1 + 1, j0 : j1 + 1])
        self.age[i0 : i1 + 1, j0 : j1 + 1][inside] = 0.0
        return int(inside.sum())

    def searched_before(self, region: BaseGeometry, age: float) -> int:
        """The cells whose centres lie in `region` were searched `age` seconds ago (a map
        given beforehand): their timers read at most `age`, the latest search counting
        where several overlap. Returns how many cells it covers."""
        if region.is_empty:
            return 0
        x0, y0, x1, y1 = region.bounds  # only the cells under its bounds are tested
        i0, i1 = max(0, int(x0 / self.cell)), min(self.nx - 1, int(x1 / self.cell))
        j0, j1 = max(0, int(y0 / self.cell)), min(self.ny - 1, int(y1 / self.cell))
        if i1 < i0 or j1 < j0:
            return 0
        window = self.age[i0 : i1 + 1, j0 : j1 + 1]
        inside = shapely.contains_xy(region, self.cx[i0 : i1 + 1, j0 : j1 + 1],
                                     self.cy[i0 : i1 + 1, j0 : j1 + 1])
        window[inside] = np.minimum(window[inside], age)
        return int(inside.sum())

    def cells_in(self, region: BaseGeometry) -> np.ndarray:
        """Boolean mask of the cells whose centres lie in `region`."""
        return shapely.contains_xy(region, self.cx, self.cy)

    def centre(self, i: int, j: int) -> Point:
        return ((i + 0.5) * self.cell, (j + 0.5) * self.cell)
