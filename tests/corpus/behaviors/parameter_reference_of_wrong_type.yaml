# expect: 10:30: behavior.states.a.parameters.duration: behaviour parameter 'region' is str, but this parameter needs float
behavior:
  parameters:
    region: {type: str}
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: $region}
      transitions: {done: done}
