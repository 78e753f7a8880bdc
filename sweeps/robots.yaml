# yaml-language-server: $schema=sweep.schema.json
# How the group's size changes sim1 (Sec. VI: "the number of robots"): 2, 3 and 4 robots
# at the grasp positions, with the exact program and the greedy, noise on, 5 seeds.
name: robots
scenarios: [../scenarios/sim1.yaml]
seeds: {from: 1, count: 5}
robots: [2, 3, 4]
assigner: [paper, greedy]
params: {sensor.position_noise: 0.1, odometry.drift: 0.02, odometry.landmark_correction: true}
