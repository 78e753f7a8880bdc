# yaml-language-server: $schema=scenario.schema.json
# Two handling objects: each truck to its own goal along its own lane, a box in
# each lane, six robots (count fills each object's holes in turn: three a truck). The run
# ends when both have reached their goals; docs/decisions.md, "Many objects".
name: two-objects
description: Two trucks, each to its own goal, six robots and a box in each lane
seed: 1
duration: 900
world: {size: [14.0, 9.0]}
objects:
  - {name: north, pose: [2.0, 6.5, 0.0], goal: [11.5, 6.5]}
  - {name: south, pose: [2.0, 2.5, 0.0], goal: [11.5, 2.5]}
robots: {count: 6}
obstacles:
  - {type: box, pose: [6.0, 6.6, 0.0]}
  - {type: box, pose: [8.0, 2.3, 0.0]}
