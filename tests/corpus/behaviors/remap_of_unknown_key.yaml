# expect: 9:15: behavior.states.a.remap.target: remaps 'target', which is not a userdata key of this state (its keys: none)
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      remap: {target: goal}
      transitions: {done: done}
