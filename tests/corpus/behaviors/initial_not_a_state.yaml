# expect: 4:12: behavior.initial: initial state 'start' is not one of the states
behavior:
  outcomes: [done]
  initial: start
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: done}
