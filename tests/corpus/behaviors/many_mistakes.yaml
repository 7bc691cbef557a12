# expect: 6:3: behavior: missing initial state: add 'initial:' naming one of a, b
# expect: 9:13: behavior.states.a.type: unknown state type 'utility.wiat' (did you mean 'utility.wait'?)
# expect: 13:7: behavior.states.b: missing required parameter 'message' of state type 'utility.log'
# expect: 14:27: behavior.states.b.transitions.done: transition to a missing state 'c': not a state here nor an outcome of the container
behavior:
  outcomes: [done]
  states:
    a:
      type: utility.wiat
      parameters: {duration: 1}
      transitions: {done: done}
    b:
      type: utility.log
      transitions: {done: c}
