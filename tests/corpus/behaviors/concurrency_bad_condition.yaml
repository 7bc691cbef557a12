# expect: 14:42: behavior.states.both.conditions[0].all.c: no state 'c' in this concurrency
# expect: 15:21: behavior.states.both.conditions[1].outcome: 'finished' is not an outcome of the concurrency (done)
behavior:
  outcomes: [done]
  initial: both
  states:
    both:
      type: concurrency
      outcomes: [done]
      states:
        a: {type: utility.wait, parameters: {duration: 1}}
        b: {type: utility.wait, parameters: {duration: 2}}
      conditions:
        - {outcome: done, all: {a: done, c: done}}
        - {outcome: finished, any: {a: done}}
      transitions: {done: done}
