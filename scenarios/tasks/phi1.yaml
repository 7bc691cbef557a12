# Experiment I (paper section 7.4): two mobile bases check stations A1-A3 and
# deliver every ready product to the final location F.
task:
  name: phi1
  description: check and deliver at three assembly stations
  patterns:
    - {pattern: check_and_deliver, station: A1, target: F}
    - {pattern: check_and_deliver, station: A2, target: F}
    - {pattern: check_and_deliver, station: A3, target: F}
