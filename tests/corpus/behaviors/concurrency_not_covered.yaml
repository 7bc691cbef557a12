# expect: 16:9: behavior.states.both.conditions: no condition holds when the states end with a=done, b=small
behavior:
  outcomes: [done, failed]
  userdata: {n: 1}
  initial: both
  states:
    both:
      type: concurrency
      outcomes: [done, failed]
      states:
        a: {type: utility.wait, parameters: {duration: 1}}
        b:
          type: utility.decide
          parameters: {cases: {big: "n > 0"}, otherwise: small}
      conditions:
        - {outcome: done, all: {a: done, b: big}}
      transitions: {done: done, failed: failed}
