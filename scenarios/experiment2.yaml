# Experiment II (paper section 7.4): specification of human-robot interaction.
# A worker at A1 (with an external Panda assembly routine) points at the supplies s1 or s2
# needed; the station's gesture camera observes the need, the mobile bases deliver.
scenario: experiment2
description: two TIAGo bases and the assembly station A1, phi2 = check supplies s1, s2
world:
  map: lab
  needs:
    A1: {interval: [60, 240], supplies: [s1, s2]}
  supplies: {s1: S1, s2: S2}
  handover: {delay: [3, 8]}
team:
  - {name: M1, robot: tiago_base, start: home}
  - {name: M2, robot: tiago_base, start: F}
  - {name: AS, robot: assembly_station}
task: tasks/phi2.yaml
run: {duration: 900, seed: 1, tick: 0.1}
