# expect: 14:31: behavior.states.inner.states.a.transitions.done: transition to a missing state 'done': not a state here nor an outcome of the container
behavior:
  outcomes: [done]
  initial: inner
  states:
    inner:
      type: statemachine
      outcomes: [ok]
      initial: a
      states:
        a:
          type: utility.wait
          parameters: {duration: 1}
          transitions: {done: done}
      transitions: {ok: done}
