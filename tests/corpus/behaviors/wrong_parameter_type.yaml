# expect: 9:19: behavior.states.a.parameters.duration: parameter 'duration' of state type 'utility.wait': expected float, got a string ('soon')
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters:
        duration: soon
      transitions: {done: done}
