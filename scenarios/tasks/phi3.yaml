# Experiment III: as phi2, and the HEBI arm at A1 completes its assembly routine
# before the need may be known.
task:
  name: phi3
  description: supplies on request, after each assembly at A1
  patterns:
    - {pattern: check_supplies, station: A1, supply: s1}
    - {pattern: check_supplies, station: A1, supply: s2}
    - {pattern: assembly, station: A1}
