behavior:
  name: t_check
  description: test behaviour for the coordinator tests
  parameters:
    station: {type: str}
    duration: {type: float}
    p: {type: float, default: 1.0}
    fail: {type: float, default: 0.0}
  outcomes: [ready, busy, failed]
  initial: act
  states:
    act:
      type: coordtest.chance
      parameters: {duration: $duration, p: $p, fail: $fail}
      transitions: {first: ready, second: busy, failed: failed}
