# A small, quick scenario for the end-to-end tests: two robots, no obstacles, a 2 m trip.
name: small
seed: 3
duration: 240
world: {size: [6.0, 4.0]}
object: {pose: [1.5, 2.0, 0.0], goal: [3.5, 2.0]}
robots: {count: 2}
obstacles:
  - {type: wall, size: [0.4, 0.4], pose: [4.5, 3.3, 0.0]}
