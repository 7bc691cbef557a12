behavior:
  name: t_go
  description: test behaviour for the coordinator tests
  parameters:
    region: {type: str}
    duration: {type: float}
    p: {type: float, default: 1.0}
    fail: {type: float, default: 0.0}
  outcomes: [arrived, failed]
  initial: act
  states:
    act:
      type: coordtest.chance
      parameters: {duration: $duration, p: $p, fail: $fail}
      transitions: {first: arrived, second: arrived, failed: failed}
