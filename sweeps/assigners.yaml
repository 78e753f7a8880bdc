# yaml-language-server: $schema=sweep.schema.json
# Every built-in assigner on simulations 1-3 (noise-free, as in Sec. V: one seed each
# tells all) and with the experiment's noise (10 seeds: the spread). Generated worlds join
# by uncommenting the last scenario: {generate: FAMILY}, one world per seed, FAMILY one of
# the generator's families (docs/sweeps.md; cotransport generate --help).
# benchmarks/compare_assigners.py runs this comparison and writes docs/assigners.md's tables.
#
#   cotransport sweep sweeps/assigners.yaml --out results/assigners
name: assigners
description: paper, greedy, hungarian, auction and random on sim1-3 with the experiment's noise
scenarios:
  - ../scenarios/sim1.yaml
  - ../scenarios/sim2.yaml
  - ../scenarios/sim3.yaml
  # - {generate: cluttered}
seeds: {from: 1, count: 10}
assigner: [paper, greedy, hungarian, auction, random]
params:
  sensor.position_noise: 0.1
  odometry.drift: 0.02
  odometry.landmark_correction: true
