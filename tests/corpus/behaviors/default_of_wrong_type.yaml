# expect: 4:33: behavior.parameters.times.default: default does not fit type int: expected int, got a number (1.5)
behavior:
  parameters:
    times: {type: int, default: 1.5}
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: done}
