# expect: 9:33: behavior.states.a.transitions.finished: state 'a' has no outcome 'finished'; its outcomes are done
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: done, finished: done}
