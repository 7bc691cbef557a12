# Experiment I (paper section 7.4): distribution of collaborative tasks.
# Two TIAGo bases repeatedly check A1-A3 for finished products and deliver them to F.
scenario: experiment1
description: two TIAGo bases, phi1 = check and deliver at A1, A2, A3
world:
  map: lab
  # a product is finished 1.5-4 minutes after the previous one left the station
  products:
    A1: {interval: [90, 240]}
    A2: {interval: [90, 240]}
    A3: {interval: [90, 240]}
  handover: {delay: [3, 8]}       # the worker loads and unloads by hand
team:
  - {name: M1, robot: tiago_base, start: home}
  - {name: M2, robot: tiago_base, start: F}
task: tasks/phi1.yaml
run: {duration: 900, seed: 1, tick: 0.1}
