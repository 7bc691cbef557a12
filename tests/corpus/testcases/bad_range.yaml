# expect: 9:37: cases[0].expect.userdata.detections: expected a value, or {between: [low, high]} for a number
test: broken
cases:
  - name: a range the wrong way round
    level: state
    state: perception.region_scan
    parameters: {station: A1}
    kind: tiago_base
    expect: {userdata: {detections: {between: [5, 1]}}}
