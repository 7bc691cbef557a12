# expect: 7:1: extras: unknown key in a behaviour file; expected one of: behavior
behavior:
  outcomes: [done]
  initial: a
  states:
    a: {type: utility.wait, parameters: {duration: 1}, transitions: {done: done}}
extras: 1
