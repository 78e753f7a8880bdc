# yaml-language-server: $schema=scenario.schema.json
# Simulation 1 of Miyata et al. (2002), Sec. V-B, Fig. 6 and Fig. 9: robot group A (four
# robots) in an unknown world with two removable boxes on the path.
#
# The story (tests/test_reproduction.py checks it from the trace): the robots handle the
# object while searching around it from the start; a robot finds an obstacle; two of the
# four leave the object to displace the boxes at about 48 s while the other two keep
# transporting it; they come back and all four handle it to the goal. Robots are sent to
# search before they are sent to displace (Sec. V-B, on Fig. 7(c)-(d)).
#
# Why this layout. The object starts at (2, 4) and goes along the beeline y = 4 to the
# goal; the formation (truck plus robots) sweeps the corridor 3.3 <= y <= 4.7.
# - Box A (4.6, 4.7) overlaps the upper edge of the corridor and is pushed up; box B
#   (4.2, 3.55) overlaps the lower edge and is pushed down (Fig. 5: destinations that do
#   not overlap). Two boxes: with four robots every priority level is feasible and
#   displacing's N_min (the number of boxes) sends exactly two robots away.
# - Found at about the same time, after the first move: nothing is found during the
#   initial search (0-30 s): A's near edge is 2.0 m from the front-upper robot, B's 1.6 m
#   from the front-lower one, both beyond the 1.5 m sensor. Once the object has moved
#   0.6 m (36 s) both are within reach of the front robots and inside R_c = 2.5 m.
# - Both visible from the front-upper grasp position (the robot group B keeps, sim2.yaml):
#   B's top edge (y 3.75) shows over the truck's front corner within 1.5 m of it, so the
#   two-robot group finds both boxes before anyone leaves.
# - Lanes of at least 0.5 m: 0.75 m between the boxes, 0.7 m between B and the truck's
#   front, so a robot can get behind each box (above B, below A).
# Sensitivity (checked when the layout was chosen): the stories of sim1 and sim2 hold with
# box A moved up to 0.03 m along x and box B up to 0.03 m along x or 0.05 m along y; a
# further 0.05 m breaks some sim1 runs (a displacer's route brushes box B back into the
# path and a third robot is sent, or a box ends pinned against the other), and B closer
# than x = 4.1 is seen before the first move.
name: sim1
description: Simulation 1 of the paper, robot group A (4 robots), removable boxes in the way
seed: 1
duration: 600
world: {size: [12.0, 8.0]}
object: {pose: [2.0, 4.0, 0.0], goal: [10.0, 4.0]}
robots: {count: 4}
obstacles:
  - {type: box, pose: [4.6, 4.7, 0.0]}
  - {type: box, pose: [4.2, 3.55, 0.0]}
