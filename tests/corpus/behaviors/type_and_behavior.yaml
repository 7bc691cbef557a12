# expect: 7:7: behavior.states.a: a state has exactly one of 'type' (a state type or container) or 'behavior' (an embedded behaviour)
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      behavior: sample_patrol
      transitions: {done: done}
