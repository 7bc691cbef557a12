# expect: 10:30: behavior.states.a.parameters.duration: '$paus' refers to an unknown behaviour parameter (did you mean 'pause'?)
behavior:
  parameters:
    pause: {type: float, default: 1.0}
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: $paus}
      transitions: {done: done}
