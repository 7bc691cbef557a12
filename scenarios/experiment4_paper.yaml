# Experiment IV at the paper's pace: the same team and task as experiment4.yaml, with the
# world's `pace: paper` rates, so that checks find products and supply needs about as
# often as in the paper's run (Table 1: 3 of 18 product checks, 4 of 6 supply checks).
# report.md puts this run's figures next to the paper's.
scenario: experiment4_paper
description: Experiment IV with product and need rates calibrated to the paper's run
world:
  map: lab
  pace: paper
  needs:
    A1: {supplies: [s1, s2]}
  supplies: {s1: S1, s2: S2}
  handover: {delay: [3, 8]}
team:
  - {name: M1, robot: tiago_base, start: home}
  - {name: M2, robot: tiago_base, start: F}
  - {name: AS, robot: hebi_station}
task: tasks/phi4.yaml
compare: paper-experiment4   # report.md sets this run next to the paper's (docs/scenarios.md)
run: {duration: 900, seed: 1, tick: 0.1}
