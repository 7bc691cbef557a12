# Experiment IV (paper section 7.4): dynamic production assistance, everything together.
# Two TIAGo bases and the HEBI station at A1; phi4 = three check-and-deliver patterns,
# two check-supplies patterns and the assembly pattern. The paper's Fig. 15 and Table 1.
scenario: experiment4
description: two TIAGo bases and the HEBI station at A1, phi4 with all six patterns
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
team:
  - {name: M1, robot: tiago_base, start: home}
  - {name: M2, robot: tiago_base, start: F}
  - {name: AS, robot: hebi_station}
task: tasks/phi4.yaml
compare: paper-experiment4   # report.md sets this run next to the paper's (docs/scenarios.md)
run: {duration: 900, seed: 1, tick: 0.1}
