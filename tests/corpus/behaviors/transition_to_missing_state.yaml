# expect: 9:27: behavior.states.a.transitions.done: transition to a missing state 'b': not a state here nor an outcome of the container
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: b}
