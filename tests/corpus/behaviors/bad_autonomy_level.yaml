# expect: 10:24: behavior.states.a.autonomy.done: unknown autonomy level 'maximal'; expected one of off, low, high, full
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: done}
      autonomy: {done: maximal}
