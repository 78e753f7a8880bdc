# Simulation 3 of Miyata et al. (2002), Sec. V-B, Fig. 8: robot group A (four robots) with
# an unremovable object in the way.
#
# A 1.0 x 1.4 m wall (too big to be a box, so it is classed unremovable by its size, Sec.
# V-A) stands across the beeline 1.0 m ahead of the front robots. sensors, inside the 1.5 m
# sector: it is found in the first cycles ("At 3 s, robot 2 finds the unremovable object")
# and the handling planner adds a subgoal beside it (Sec. IV-C, Step 3), so the path bends
# around it.
name: sim3
description: Simulation 3 of the paper, robot group A (4 robots), an unremovable object in the way
seed: 1
duration: 600
world: {size: [12.0, 8.0]}
object: {pose: [2.0, 4.0, 0.0], goal: [10.0, 4.0]}
robots: {count: 4}
obstacles:
  - {type: wall, size: [1.0, 1.4], pose: [3.8, 4.2, 0.0]}
