"""The world generator: random, valid, solvable scenarios for robustness testing (issue 7).

    from cotransport import generate
    scenario = generate(3, family="walled")           # a validated Scenario
    world = generate_world(3, robots=(5, 8), walls=2)  # the mapping, its route, its command
    Path("w.yaml").write_text(world.yaml_text("w.yaml"))

Ranges are a number or (lo, hi), inclusive; without them the family's (default `any`:
robots 2-16, boxes 0-15, walls 0-5, size 6-30 m). What it varies: the workspace's size and
aspect; the object's start, heading and goal (at least 2 m apart); robots at the grasp
positions, scattered, or both, and more robots than grasp positions; boxes in the path,
beside it, in clusters (against each other), against walls and the workspace edge, at any
heading; walls as rotated rectangles and as polygons (convex, L and U shapes, stars, random
star-shaped outlines, smooth outlines of hundreds of vertices, now and then a repeated
vertex); sensor noise and odometry drift (with the landmark correction and the localize
task of the experiment). Each world passes `scenario_from_dict` and is solvable in the sense
of `cspace`: the formation (truck plus robots at every grasp position) has a route from the
start to the goal around the walls, boxes removed. Otherwise it is drawn again.

`family="warehouse"` (issue 10) is a family of its own, with many objects:
`generate(1, family="warehouse", robots=1000, objects=250)` draws racks in rows with
aisles, docks and goals, robots over the floor and boxes in the aisles, on a floor that
grows with the team; every object's formation has a route from its dock to its goal
(`worldgen.warehouse`).

The package is `worldgen`, not `generate`: `cotransport.generate` is the function, and a
submodule of that name would shadow it once imported.
"""

from cotransport.worldgen.cspace import Route, formation_route, scenario_route
from cotransport.worldgen.families import (
    BENCHMARK_FAMILIES,
    FAMILIES,
    Family,
    GenerateError,
    check_range,
    format_range,
    parse_range,
)
from cotransport.worldgen.world import GeneratedWorld, generate, generate_world

__all__ = [
    "BENCHMARK_FAMILIES",
    "FAMILIES",
    "Family",
    "GenerateError",
    "GeneratedWorld",
    "Route",
    "check_range",
    "format_range",
    "formation_route",
    "generate",
    "generate_world",
    "parse_range",
    "scenario_route",
]
