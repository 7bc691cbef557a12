behavior:
  name: check_station
  description: >
    Decide whether a product is ready at a station the robot stands at (paper
    section 4.1): average the laser hits in the station's scan area over repeated
    scans; ready above the threshold, busy below it.
  parameters:
    station: {type: str, description: "the station to look at: A1, A2 or A3"}
  outcomes: [ready, busy, failed]
  initial: scan
  states:
    scan:
      type: perception.region_scan
      parameters: {station: $station, scans: 10, interval: 0.5, threshold: 3.0}
      transitions: {ready: ready, busy: busy, failed: failed}
