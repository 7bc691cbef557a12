# A small team for the hostile-run corpus and the kill-anywhere test: two bases, phi1.
scenario: hostile
description: a small run to be interrupted, killed, refused and starved of disk
world:
  map: lab
  products:
    A1: {interval: [20, 40]}
    A2: {interval: [20, 40]}
    A3: {interval: [20, 40]}
  handover: {delay: [1, 2]}
team:
  - {name: M1, robot: tiago_base, start: home}
  - {name: M2, robot: tiago_base, start: F}
task: ../../../../scenarios/tasks/phi1.yaml
run: {duration: 5, seed: 3, tick: 0.1}
