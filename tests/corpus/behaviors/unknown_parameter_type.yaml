# expect: 4:20: behavior.parameters.region.type: unknown parameter type 'string'; expected one of str, int, float, bool, list, dict, any
behavior:
  parameters:
    region: {type: string}
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: done}
