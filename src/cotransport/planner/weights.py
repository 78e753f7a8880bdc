"""The weight coefficients w_ij of the performance index PI (Sec. III-C, eq. (1)).

The paper writes

    w_ij = C0 * C_num,i * C_config-task,i + C1 * C_config-rob,ij
    C_num = C_surp when n_freerob > N_min, C_lack otherwise

with C_config-rob = alpha x distance (Table I(f)), alpha = 1 without occlusion and 10
with it. Since PI is maximised yet the nearest robot is to be preferred, the distance
must cost; we read (docs/paper-reading.md, Sec. 3, "The sign of the distance term")

    w_ij = C0 * C_num,i * C_config-task,i - C1 * alpha_ij * d_ij.

Occlusion rule (ours; the paper says only "with occlusion"). alpha_ij = alpha_occluded
when the straight way from robot j to the target of instance i, swept by the robot's
radius, crosses an occluder (the handling object's footprint or a known obstacle):

1. The segment robot -> target is shortened by `robot_radius` at both ends. The robot's
   own disc (it may be pressed against the object it holds) and the disc it will occupy
   at the target (a grasp position touches the object's side) are contact, not
   occlusion. When the robot is within 2 radii of the target nothing can lie between.
2. An occluder counts when it comes within `robot_radius - graze` of the shortened
   segment. `graze` (default 5 cm, about the grasp reach and compliance stroke) lets a
   robot run along a side it is touching, e.g. from one grasp position to the next on
   the same side of the object, without being counted occluded.
3. An occluder that contains the target point is the thing to be reached (the box a
   displacing robot pushes): it never occludes its own instance. An occluder that
   contains the robot's position (a belief error) is ignored for that robot, as in
   `geometry.shortest_path`.
4. A sensing-only instance is not reached but looked at: its robot need not move, so
   its occlusion is the line of sight, a thin ray from the robot's centre (where the
   sensor is) to the target. A robot holding the object sees along its side but not
   through it, and so is not sent to search what the object hides from it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from cotransport.planner.belief import RobotState
from cotransport.planner.instances import Ability, TaskInstance

LINE_OF_SIGHT = 1e-3  # m: the "radius" of a ray, rule 4


def c_num(C_surp: float, C_lack: float, n_free: int, n_min: int) -> float:
    """C_num of Sec. III-C: C_surp "when n_freerob > N_min", C_lack otherwise."""
    return C_surp if n_free > n_min else C_lack


def occlusion_matrix(
    robot_xy: np.ndarray,
    target_xy: np.ndarray,
    occluders: Sequence[BaseGeometry],
    *,
    robot_radius: float,
    graze: float = 0.05,
) -> np.ndarray:
    """Boolean (n_targets x n_robots): whether the robot's straight way to the target is
    occluded, by the rule in the module docstring (Table I(f): alpha "with occlusion").

    "Within `robot_radius - graze` of an occluder" is tested as "intersects the occluder
    grown by that much" (`buffer`, 8 segments a quarter circle: its arcs fall at most
    0.5 % short, under 1 mm here). Vectorised: most pairs are tested in one call against the
    prepared union of the grown occluders; the few pairs that have an exclusion (the
    target or the robot inside an occluder) go through an STRtree query and are filtered.
    """
    robot_xy = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    target_xy = np.asarray(target_xy, dtype=float).reshape(-1, 2)
    n_t, n_r = len(target_xy), len(robot_xy)
    occluded = np.zeros((n_t, n_r), dtype=bool)
    occ = np.asarray([g for g in occluders if g is not None and not g.is_empty], dtype=object)
    if n_t == 0 or n_r == 0 or len(occ) == 0:
        return occluded
    m = len(occ)

    # Shortened segments p + r u .. q - r u, only for pairs farther apart than 2 radii.
    delta = target_xy[:, None, :] - robot_xy[None, :, :]
    d = np.hypot(delta[..., 0], delta[..., 1])
    ti, rj = np.nonzero(d > 2.0 * robot_radius)
    if len(ti) == 0:
        return occluded
    u = delta[ti, rj] / d[ti, rj, None]
    a = robot_xy[rj] + robot_radius * u
    b = target_xy[ti] - robot_radius * u
    segments = shapely.linestrings(np.stack([a, b], axis=1))
    grown = shapely.buffer(occ, max(0.0, robot_radius - graze), quad_segs=8)

    # Exclusions: the occluder holding the target, the occluder holding the robot.
    raw_tree = shapely.STRtree(occ)
    t_in, t_occ = raw_tree.query(shapely.points(target_xy), predicate="within")
    r_in, r_occ = raw_tree.query(shapely.points(robot_xy), predicate="within")
    special = np.isin(ti, t_in) | np.isin(rj, r_in)

    union = shapely.union_all(grown)
    shapely.prepare(union)
    hit = shapely.intersects(union, segments)
    plain = np.flatnonzero(hit & ~special)
    occluded[ti[plain], rj[plain]] = True
    spec = np.flatnonzero(hit & special)
    if len(spec):  # refine: which grown occluders does it hit, less the excluded ones
        s_idx, o_idx = shapely.STRtree(grown).query(segments[spec])  # bounding boxes
        seg = spec[s_idx]
        keep = ~np.isin(ti[seg] * m + o_idx, t_in * m + t_occ)
        keep &= ~np.isin(rj[seg] * m + o_idx, r_in * m + r_occ)
        seg, o_idx = seg[keep], o_idx[keep]
        shapely.prepare(grown)
        hit2 = shapely.intersects(grown[o_idx], segments[seg])
        occluded[ti[seg[hit2]], rj[seg[hit2]]] = True
    return occluded


def weight_matrix(
    instances: Sequence[TaskInstance],
    robots: Sequence[RobotState],
    c_num: Mapping[str, float],
    occluders: Sequence[BaseGeometry],
    *,
    C0: float,  # the paper's symbols
    C1: float,
    alpha_occluded: float,
    robot_radius: float,
    graze: float = 0.05,
) -> np.ndarray:
    """w_ij of Sec. III-C for every instance i (rows) and robot j (columns).

    w_ij = C0 * C_num,i * C_config-task,i - C1 * alpha_ij * d_ij, where C_num,i is
    `c_num[instance.task]` (see `c_num()`), C_config-task,i is `instance.config_task`,
    d_ij the Euclidean distance from robot j to `instance.target` and alpha_ij is
    `alpha_occluded` when occluded (`occlusion_matrix`), else 1 (Table I(f)).
    """
    n_i, n_r = len(instances), len(robots)
    if n_i == 0 or n_r == 0:
        return np.zeros((n_i, n_r))
    target_xy = np.array([inst.target for inst in instances], dtype=float).reshape(n_i, 2)
    robot_xy = np.array([r.position for r in robots], dtype=float).reshape(n_r, 2)
    task_term = C0 * np.array([c_num[inst.task] * inst.config_task for inst in instances])
    diff = target_xy[:, None, :] - robot_xy[None, :, :]
    d = np.hypot(diff[..., 0], diff[..., 1])
    looked_at = np.array([inst.ability is Ability.SENSE for inst in instances])
    occluded = np.zeros((n_i, n_r), dtype=bool)
    if (~looked_at).any():
        occluded[~looked_at] = occlusion_matrix(robot_xy, target_xy[~looked_at], occluders,
                                                robot_radius=robot_radius, graze=graze)
    if looked_at.any():
        occluded[looked_at] = occlusion_matrix(robot_xy, target_xy[looked_at], occluders,
                                               robot_radius=LINE_OF_SIGHT, graze=0.0)
    alpha = np.where(occluded, alpha_occluded, 1.0)
    return task_term[:, None] - C1 * alpha * d
