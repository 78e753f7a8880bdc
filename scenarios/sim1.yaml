# Simulation 1 of Miyata et al. (2002), Sec. V-B, Fig. 6: robot group A (four robots).
#
# The object starts on the left and is handled to the goal on the right along a beeline.
# Two removable 0.6 x 0.4 m boxes stand in that beeline, one each side of its centre line,
# far enough ahead (about 3.5 m) that they are found only after the group has searched
# and moved for a while: the paper's robots leave to displace them at 48 s. Two boxes,
# because with four free robots every level of the 0-1 program is feasible and
# displacing's N_min (the number of removable obstacles) sends exactly two robots away
# while the other two keep handling (Sec. V-B). Each box is pushed to its own side of the
# path, so their destinations do not overlap (Fig. 5).
name: sim1
description: Simulation 1 of the paper, robot group A (4 robots), removable boxes in the way
seed: 1
duration: 600
world: {size: [12.0, 8.0]}
object: {pose: [2.0, 4.0, 0.0], goal: [10.0, 4.0]}
robots: {count: 4}
obstacles:
  - {type: box, pose: [6.0, 4.3, 0.0]}
  - {type: box, pose: [7.0, 3.7, 0.0]}
