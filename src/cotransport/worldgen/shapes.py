"""Wall outlines for the world generator: rectangles and polygons, convex and concave.

Each function draws one outline about (0, 0) with characteristic radius `r` (m) from a
numpy Generator; the caller rotates and places it. Every outline is a simple polygon
(validity is checked again after rounding to millimetres).
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np
import shapely
from shapely.geometry import Polygon

#: Kinds of wall outline, and how many vertices each has.
SHAPES = ("rect", "convex", "L", "U", "star", "blob", "many")


def _radial(angles: np.ndarray, radii: np.ndarray) -> Polygon:
    return Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))


def convex(rng: np.random.Generator, r: float) -> Polygon:
    """Convex hull of 5-14 points in an ellipse: 3 to 14 vertices."""
    k = int(rng.integers(5, 15))
    a = rng.uniform(0, 2 * math.pi, k)
    rad = r * np.sqrt(rng.uniform(0.2, 1.0, k))
    squash = rng.uniform(0.4, 1.0)
    pts = np.column_stack([rad * np.cos(a), squash * rad * np.sin(a)])
    # (The hull of 5 or more random points of an ellipse is a polygon.)
    return cast(Polygon, shapely.MultiPoint(pts).convex_hull)


def l_shape(rng: np.random.Generator, r: float) -> Polygon:
    """An L: two bars of a random thickness meeting at a corner (6 vertices, concave)."""
    a, b = r * rng.uniform(1.0, 2.0), r * rng.uniform(0.8, 2.0)
    t = r * rng.uniform(0.2, 0.6)
    return Polygon([(0, 0), (a, 0), (a, t), (t, t), (t, b), (0, b)])


def u_shape(rng: np.random.Generator, r: float) -> Polygon:
    """A U (8 vertices, concave); its mouth may be wide enough to hold a robot or a box."""
    w, h = r * rng.uniform(1.2, 2.4), r * rng.uniform(0.8, 2.0)
    t = r * rng.uniform(0.15, 0.45)
    return Polygon([(0, 0), (w, 0), (w, h), (w - t, h), (w - t, t), (t, t), (t, h), (0, h)])


def star(rng: np.random.Generator, r: float) -> Polygon:
    """A star with 4-12 points, alternating outer and inner radii (8-24 vertices)."""
    k = int(rng.integers(4, 13))
    a = np.arange(2 * k) * (math.pi / k) + rng.uniform(0, math.pi / k)
    inner = rng.uniform(0.3, 0.7)
    rad = np.where(np.arange(2 * k) % 2 == 0, r, r * inner) * rng.uniform(0.85, 1.0, 2 * k)
    return _radial(a, rad)


def blob(rng: np.random.Generator, r: float) -> Polygon:
    """A random star-shaped polygon (6-40 vertices, usually concave)."""
    k = int(rng.integers(6, 41))
    a = np.sort(rng.uniform(0, 2 * math.pi, k))
    return _radial(a, r * rng.uniform(0.35, 1.0, k))


def many(rng: np.random.Generator, r: float) -> Polygon:
    """A smooth wavy outline with 100-800 vertices (few are corners, most are not)."""
    k = int(rng.integers(100, 801))
    a = np.arange(k) * (2 * math.pi / k)
    rad = np.ones(k)
    for harmonic in range(2, 7):
        rad += rng.uniform(-0.12, 0.12) * np.cos(harmonic * a + rng.uniform(0, 2 * math.pi))
    return _radial(a, r * rad / rad.max())


def draw(kind: str, rng: np.random.Generator, r: float) -> Polygon:
    """One outline of `kind` (not "rect": rectangles are written as pose and size)."""
    makers = {"convex": convex, "L": l_shape, "U": u_shape, "star": star, "blob": blob,
              "many": many}
    return makers[kind](rng, r)
