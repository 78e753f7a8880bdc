# yaml-language-server: $schema=sweep.schema.json
# The parameters Sec. VI leaves to design, studied as the paper's closing discussion asks:
# the timer threshold T_old (search around) and the weight C0 of the dynamic priority
# against C1 = 1/m of the distance, on simulations 1-3 with the experiment's
# imperfections (Sec. VI: measurement noise, dead-reckoning drift, landmark correction)
# so that the ten seeds are ten different runs. 3 x 10 x 3 x 3 = 270 runs.
#
#   cotransport sweep sweeps/paper_study.yaml --out results/paper_study
name: paper_study
description: T_old and C0/C1 on sim1-3 with the experiment's noise, 10 seeds
scenarios: [../scenarios/sim1.yaml, ../scenarios/sim2.yaml, ../scenarios/sim3.yaml]
seeds: {from: 1, count: 10}
assigner: paper
params:
  T_old: [45, 90, 180]              # s; 90 is configs/paper.yaml's choice
  C0: [50.0, 100.0, 200.0]          # with C1 = 1/m: the priority-to-distance ratio
  sensor.position_noise: 0.1        # m, as scenarios/experiment.yaml
  odometry.drift: 0.02              # m/m
  odometry.landmark_correction: true
combine: product
