# expect: 7:7: behavior.states.a: missing required parameter 'duration' of state type 'utility.wait'
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      transitions: {done: done}
