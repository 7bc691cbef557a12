# expect: 10:7: behavior.states.inner.remap: inline containers share their behaviour's userdata; remap the states inside them
behavior:
  outcomes: [done]
  initial: inner
  states:
    inner:
      type: statemachine
      outcomes: [done]
      initial: a
      remap: {x: y}
      states:
        a: {type: utility.wait, parameters: {duration: 1}, transitions: {done: done}}
      transitions: {done: done}
