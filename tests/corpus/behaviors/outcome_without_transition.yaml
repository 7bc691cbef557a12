# expect: 9:20: behavior.states.a.transitions: outcome 'done' of state 'a' has no transition (and the container has no outcome of that name to pass it up as)
behavior:
  outcomes: [finished]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {}
