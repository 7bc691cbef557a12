# Experiment IV with every skill fault at 20 %: blocked paths, failed grasps, missed
# detections. The team must still complete iterations and keep the task on the trace.
scenario: experiment4_faults
description: Experiment IV with skill faults at 20 %
world:
  map: lab
  products:
    A1: {interval: [90, 240]}
    A2: {interval: [90, 240]}
    A3: {interval: [90, 240]}
  needs:
    A1: {interval: [60, 240], supplies: [s1, s2]}
  supplies: {s1: S1, s2: S2}
  handover: {delay: [3, 8]}
  faults: {navigation_blocked: 0.2, grasp_failed: 0.2, missed_detection: 0.2}
team:
  - {name: M1, robot: tiago_base, start: home}
  - {name: M2, robot: tiago_base, start: F}
  - {name: AS, robot: hebi_station}
task: tasks/phi4.yaml
compare: paper-experiment4   # report.md sets this run next to the paper's (docs/scenarios.md)
run: {duration: 900, seed: 1, tick: 0.1}
