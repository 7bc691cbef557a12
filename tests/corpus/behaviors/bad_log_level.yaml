# expect: 8:43: behavior.states.say.parameters.level: must be one of debug, info, warning, error, not 'loud'
behavior:
  outcomes: [done]
  initial: say
  states:
    say:
      type: utility.log
      parameters: {message: hello, level: loud}
      transitions: {done: done}
