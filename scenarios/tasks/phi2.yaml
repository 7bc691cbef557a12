# Experiment II: the assembly station A1 observes the worker's need for supplies
# s1 and s2; mobile bases fetch them from S1 and S2.
task:
  name: phi2
  description: supply the worker at A1 with s1 and s2 on request
  patterns:
    - {pattern: check_supplies, station: A1, supply: s1}
    - {pattern: check_supplies, station: A1, supply: s2}
