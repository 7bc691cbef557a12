# expect: 5:11: behavior.states: expected a non-empty mapping of state names to states
behavior:
  outcomes: [done]
  initial: a
  states: {}
