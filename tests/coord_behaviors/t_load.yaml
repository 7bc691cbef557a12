behavior:
  name: t_load
  description: test behaviour for the coordinator tests
  parameters:
    item: {type: str}
    station: {type: str}
    duration: {type: float}
    p: {type: float, default: 1.0}
    fail: {type: float, default: 0.0}
  outcomes: [loaded, failed]
  initial: act
  states:
    act:
      type: coordtest.chance
      parameters: {duration: $duration, p: $p, fail: $fail}
      transitions: {first: loaded, second: loaded, failed: failed}
