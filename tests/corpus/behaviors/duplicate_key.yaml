# expect: 5:3: behavior.initial: duplicate key (first at line 4)
behavior:
  outcomes: [done]
  initial: a
  initial: b
  states:
    a: {type: utility.wait, parameters: {duration: 1}, transitions: {done: done}}
