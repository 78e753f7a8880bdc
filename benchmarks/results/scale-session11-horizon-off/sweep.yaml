name: horizon-off
duration: 900.0
seeds:
  from: 1
  count: 3
params:
  robot.plan_horizon: 1000000.0
scenarios:
- generate: warehouse
  robots: 64
  objects: 16
- generate: warehouse
  robots: 32
  objects: 8
