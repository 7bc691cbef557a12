# expect: 10:16: behavior.states.check.parameters.cases: big: expected a value, found '>' at character 4 in 'n >> 3'
behavior:
  outcomes: [big, small]
  userdata: {n: 1}
  initial: check
  states:
    check:
      type: utility.decide
      parameters:
        cases: {big: "n >> 3"}
        otherwise: small
      transitions: {big: big, small: small}
