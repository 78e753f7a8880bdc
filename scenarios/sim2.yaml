# yaml-language-server: $schema=scenario.schema.json
# Simulation 2 of Miyata et al. (2002), Sec. V-B, Fig. 7: robot group B (two robots) in
# the world of Simulation 1; only the robot count differs from sim1.yaml.
#
# The story (tests/test_reproduction.py checks it from the trace): after they find the
# obstacles, both robots leave the object to displace them at about 54 s; the object
# stays still, since one robot cannot move it; the robot that comes back first waits
# (stop2) for the other; together they reach the goal, later than group A.
#
# The layout is Simulation 1's (see sim1.yaml for the reasons). What matters here: the two
# robots stand at the front-upper and back-lower grasp positions, and both boxes are
# visible from the front-upper one once the object has moved 0.6 m, so both boxes are
# known before either robot leaves; as soon as the search that comes first no longer
# needs them, both go (a cycle apart), and nobody is left to hold the object. The object
# moves later than group A's (two robots search the same area at half the rate), hence
# the later times.
name: sim2
description: Simulation 2 of the paper, robot group B (2 robots), the world of Simulation 1
seed: 1
duration: 600
world: {size: [12.0, 8.0]}
object: {pose: [2.0, 4.0, 0.0], goal: [10.0, 4.0]}
robots: {count: 2}
obstacles:
  - {type: box, pose: [4.6, 4.7, 0.0]}
  - {type: box, pose: [4.2, 3.55, 0.0]}
