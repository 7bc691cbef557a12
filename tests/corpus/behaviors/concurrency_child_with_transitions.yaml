# expect: 13:11: behavior.states.both.states.a.transitions: states of a concurrency have no transitions; the container's conditions decide its outcome
behavior:
  outcomes: [done]
  initial: both
  states:
    both:
      type: concurrency
      outcomes: [done]
      states:
        a:
          type: utility.wait
          parameters: {duration: 1}
          transitions: {done: b}
        b: {type: utility.wait, parameters: {duration: 2}}
      conditions:
        - {outcome: done, all: {a: done, b: done}}
      transitions: {done: done}
