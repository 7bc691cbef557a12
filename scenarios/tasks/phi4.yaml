# Experiment IV: all of the above. The paper lists the last pattern as phi_d(A1),
# a typo for the assembly pattern phi_a(A1) (docs/specification.md).
task:
  name: phi4
  description: dynamic production assistance
  patterns:
    - {pattern: check_and_deliver, station: A1, target: F}
    - {pattern: check_and_deliver, station: A2, target: F}
    - {pattern: check_and_deliver, station: A3, target: F}
    - {pattern: check_supplies, station: A1, supply: s1}
    - {pattern: check_supplies, station: A1, supply: s2}
    - {pattern: assembly, station: A1}
