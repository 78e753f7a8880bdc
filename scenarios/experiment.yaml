# yaml-language-server: $schema=scenario.schema.json
# The experiment of Miyata et al. (2002), Sec. VI, Table III, Fig. 11-13: two ZEN robots,
# a truck, and one movable box whose position is not known beforehand.
#
# The story (tests/test_reproduction.py checks it from the trace): a robot finds the box
# at 3 s; once the urgent area is searched one robot leaves the object to displace it
# while the other stays, only searching, and the object waits (Fig. 13, 24-72 s); the
# displacer comes back and grasps again; the same box is detected twice at different
# positions and merged (Sec. VI-B); dead-reckoning error is corrected by measuring the
# landmark on the truck (Fig. 12(e)); the run stops at 120 s short of the goal
# (Fig. 12(f)).
#
# Physical conditions and imperfections only; the algorithm's parameters stay those of
# configs/paper.yaml:
# - sensor.range 2.0 m (Table III: the experiment's CCD camera);
# - sensor.position_noise 0.1 m: the mark on the box is measured with an error, so
#   repeated detections of the box differ (by 0.1-0.3 m) and must be merged; 0.1 keeps
#   them inside merge_radius (0.35 m) -- with 0.15 m, three of seeds 1-5 see the box as
#   two or three obstacles and send the second robot to displace too;
# - odometry.drift 0.02 m/m and odometry.landmark_correction: the robots dead-reckon and
#   correct themselves from the landmark on the truck.
# Layout: a lab-sized room; the object at (1.5, 3.0) heads for (6.5, 3.0), 5 m away: with
# the stops to search and to wait for the displacer, farther than the pair gets in 120 s. The box (3.0, 2.4) stands 0.6 m ahead of the truck's
# front, overlapping the lower edge of the corridor the formation sweeps (2.3 <= y <= 3.7),
# within 2.0 m of the back-lower robot's first shot (turned straight ahead along y = 2.5),
# so it is found in the first cycle; pushed down 0.65 m it leaves the corridor with a
# 0.25 m margin, and the lane between it and the truck is 0.6 m wide.
name: experiment
description: The experiment of Sec. VI (Table III, Fig. 13), two robots, one movable box whose position is unknown
seed: 1
duration: 120
params:
  sensor.range: 2.0
  sensor.position_noise: 0.1
  odometry.drift: 0.02
  odometry.landmark_correction: true
  sensor.landmark_noise: 0.01
world: {size: [8.0, 6.0]}
object: {pose: [1.5, 3.0, 0.0], goal: [6.5, 3.0]}
robots: {count: 2}
obstacles:
  - {type: box, pose: [3.0, 2.4, 0.0]}
# The map given beforehand (Sec. VI-B: "Robots start to transport after being given the
# map in Fig. 12(a) beforehand"; the figure is lost): the room, whose walls are the
# workspace's edges, known to the planner from world.size. Not read into it: the box
# (Sec. VI: "a removable object whose position is unknown beforehand") and any searched
# area (Fig. 13 has required search instances from the first cycle, "Both of the robots
# 'searched around'", which a disc searched less than T_old before would not have; one
# searched longer ago is as good as unsearched). docs/decisions.md, "The experiment's
# given map".
map: {obstacles: [], searched: []}
# The paper's task (2), "recognizing own position by measuring known landmarks" (Sec.
# III-A), runs beside the three of Table I here: the experiment's robot measured the
# landmark on the object before grasping again (Sec. VI-B, Fig. 12(e)).
tasks: [search, displace, handle, localize]
