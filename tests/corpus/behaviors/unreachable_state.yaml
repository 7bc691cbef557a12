# expect: 10:5: behavior.states.orphan: state 'orphan' is unreachable from the initial state 'a'
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: done}
    orphan:
      type: utility.log
      parameters: {message: never}
      transitions: {done: a}
