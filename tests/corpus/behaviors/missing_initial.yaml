# expect: 3:3: behavior: missing initial state: add 'initial:' naming one of a
behavior:
  outcomes: [done]
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: done}
