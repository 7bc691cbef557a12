# expect: 4:17: behavior.output_keys[0]: output key 'pose' is never written by any state
behavior:
  outcomes: [done]
  output_keys: [pose]
  initial: a
  states:
    a:
      type: utility.set
      parameters: {values: {place: A1}}
      transitions: {done: done}
