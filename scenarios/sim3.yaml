# yaml-language-server: $schema=scenario.schema.json
# Simulation 3 of Miyata et al. (2002), Sec. V-B, Fig. 8: robot group A (four robots) with
# an unremovable object in the way.
#
# The story (tests/test_reproduction.py checks it from the trace): a robot finds the
# unremovable object in the first cycles ("At 3 s, robot 2 finds the unremovable
# object"); the handling planner adds subgoals beside it (Sec. IV-C, Step 3) and the
# transport path bends around it; the object never sweeps over it and reaches the goal.
#
# Why this layout: a 1.0 x 2.0 m wall (too big to be a box: classed unremovable by its
# size, Sec. V-A) spans x 3.1-4.1, y 3.5-5.5. It blocks the corridor the object sweeps on
# its beeline (3.7 <= y <= 4.3 for the truck), and its near edge is 0.5 m ahead of the
# truck and 0.8 m from the front-upper robot, so the first shots turned ahead and up see
# it (a shorter wall, reaching only y 4.9, is seen a cycle or two later). It reaches 1.5 m
# above the path and only 0.5 m below, so the detour goes below it, the side needing the
# smaller move; the bottom wall of the workspace is 3.5 m further down, room for the
# search and the formation.
name: sim3
description: Simulation 3 of the paper, robot group A (4 robots), an unremovable object in the way
seed: 1
duration: 600
world: {size: [12.0, 8.0]}
object: {pose: [2.0, 4.0, 0.0], goal: [10.0, 4.0]}
robots: {count: 4}
obstacles:
  - {type: wall, size: [1.0, 2.0], pose: [3.6, 4.5, 0.0]}
