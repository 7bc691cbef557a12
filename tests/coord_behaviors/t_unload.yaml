behavior:
  name: t_unload
  description: test behaviour for the coordinator tests
  parameters:
    item: {type: str}
    station: {type: str}
    duration: {type: float}
    p: {type: float, default: 1.0}
    fail: {type: float, default: 0.0}
  outcomes: [unloaded, failed]
  initial: act
  states:
    act:
      type: coordtest.chance
      parameters: {duration: $duration, p: $p, fail: $fail}
      transitions: {first: unloaded, second: unloaded, failed: failed}
