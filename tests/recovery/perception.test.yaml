# Recovery tests of the shipped perception behaviours: check_station (the base's laser
# scan of a station) and check_need (the station camera's gesture check, one retry).
test: perception
cases:
  - name: a ready product at the station reads ready
    level: state
    state: perception.region_scan
    parameters: {station: A1, scans: 4}
    kind: tiago_base
    components: {start: A1}
    world: {products: {A1: {ready: true}}}
    expect:
      outcome: ready
      userdata: {detections: {between: [3, 48]}}

  - name: an empty station reads busy
    level: behavior
    behavior: check_station
    parameters: {station: A2}
    kind: tiago_base
    components: {start: A2}
    world: {products: {A2: {}}}
    expect:
      outcome: busy
      within: 5.5

  - name: a missed detection makes a ready station read busy (no retry in check_station)
    level: behavior
    behavior: check_station
    parameters: {station: A1}
    kind: tiago_base
    components: {start: A1}
    world: {products: {A1: {ready: true}}}
    faults: {missed_detection: 1}
    expect:
      outcome: busy
      events: [{kind: world.fault, fault: missed_detection}]

  - name: a station cannot be checked from elsewhere
    level: behavior
    behavior: check_station
    parameters: {station: A3}
    kind: tiago_base
    components: {start: home}
    expect:
      outcome: failed
      absent: [state.retry]

  - name: an unreadable gesture is looked at once more, then read
    level: behavior
    behavior: check_need
    parameters: {station: A1}
    substitute: {watch: [unknown, need_s2]}
    expect:
      outcome: need_s2
      events:
        - {kind: state.exited, path: watch, outcome: unknown}
        - {kind: state.retry, path: watch, outcome: unknown, attempt: 1, times: 1}
        - {kind: state.exited, path: watch, outcome: need_s2}

  - name: unreadable twice, the need stays unknown and the skill fails
    level: behavior
    behavior: check_need
    parameters: {station: A1}
    substitute: {watch: unknown}
    expect:
      outcome: failed
      events:
        - {kind: state.retry, path: watch, attempt: 1}
        - {kind: state.exited, path: watch, outcome: unknown}
        - {kind: behavior.finished, outcome: failed}

  - name: the camera sees the worker point at s1
    level: behavior
    behavior: check_need
    parameters: {station: A1}
    kind: assembly_station
    world: {needs: {A1: {initial: s1, supplies: [s1, s2]}}, supplies: {s1: S1, s2: S2}}
    expect:
      outcome: need_s1
      absent: [state.retry]

  - name: a worker hidden from the camera is looked for again
    level: behavior
    behavior: check_need
    parameters: {station: A1}
    kind: assembly_station
    world: {needs: {A1: {initial: s2, supplies: [s1, s2]}}, supplies: {s1: S1, s2: S2}}
    faults: {missed_detection: 1}
    expect:
      outcome: need_s2
      events:
        - {kind: world.fault, fault: missed_detection}
        - {kind: state.retry, path: watch, outcome: unknown}
        - {kind: state.exited, path: watch, outcome: need_s2}
