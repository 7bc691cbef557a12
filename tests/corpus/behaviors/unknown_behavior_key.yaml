# expect: 5:3: behavior.transitons: unknown key in a behaviour; expected one of: name, description, parameters, input_keys, output_keys, userdata, outcomes, initial, states
behavior:
  outcomes: [done]
  initial: a
  transitons: {}
  states:
    a: {type: utility.wait, parameters: {duration: 1}, transitions: {done: done}}
