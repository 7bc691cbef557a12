# expect: 8:33: behavior.states.a.parameters.durration: unknown parameter 'durration' of state type 'utility.wait' (did you mean 'duration'?); its parameters are duration
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1, durration: 2}
      transitions: {done: done}
