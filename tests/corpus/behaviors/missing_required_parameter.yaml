# expect: 8:19: behavior.states.say.parameters: missing required parameter 'message' of state type 'utility.log'
behavior:
  outcomes: [done]
  initial: say
  states:
    say:
      type: utility.log
      parameters: {level: info}
      transitions: {done: done}
