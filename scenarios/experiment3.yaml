# Experiment III (paper section 7.4): integration of assembly routines.
# The HEBI arm at A1 runs a pick-and-place routine; only when it is complete may the
# worker's supply need be observed; the mobile bases deliver the supplies.
scenario: experiment3
description: two TIAGo bases and the HEBI station at A1, phi3 = phi2 and the assembly pattern
world:
  map: lab
  needs:
    A1: {interval: [60, 240], supplies: [s1, s2]}
  supplies: {s1: S1, s2: S2}
  handover: {delay: [3, 8]}
team:
  - {name: M1, robot: tiago_base, start: home}
  - {name: M2, robot: tiago_base, start: F}
  - {name: AS, robot: hebi_station}
task: tasks/phi3.yaml
run: {duration: 900, seed: 1, tick: 0.1}
