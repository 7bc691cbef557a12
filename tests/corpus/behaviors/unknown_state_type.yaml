# expect: 7:13: behavior.states.a.type: unknown state type 'utility.wiat' (did you mean 'utility.wait'?)
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wiat
      parameters: {duration: 1}
      transitions: {done: done}
