# expect: 9:20: behavior.states.patrol.parameters.pauses: unknown parameter 'pauses' of behaviour 'sample_patrol' (did you mean 'pause'?); its parameters are pause, rounds
# expect: 9:39: behavior.states.patrol.parameters.rounds: parameter 'rounds' of behaviour 'sample_patrol': expected int, got a string ('three')
behavior:
  outcomes: [done]
  initial: patrol
  states:
    patrol:
      behavior: sample_patrol
      parameters: {pauses: 1, rounds: three}
      transitions: {done: done}
