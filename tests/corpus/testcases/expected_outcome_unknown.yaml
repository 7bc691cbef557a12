# expect: 9:23: cases[0].expect.outcome: 'done' is not an outcome; expected one of ready, busy, failed, preempted
test: broken
cases:
  - name: an outcome the behaviour cannot end with
    level: behavior
    behavior: check_station
    parameters: {station: A1}
    substitute: {scan: ready}
    expect: {outcome: done}
