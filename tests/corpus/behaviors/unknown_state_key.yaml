# expect: 10:7: behavior.states.a.timeout: unknown key in a state; expected one of: type, parameters, description, transitions, remap, retry, recovery, autonomy
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: done}
      timeout: 3
