# expect: 5:13: behavior.outcomes: expected a non-empty list of outcome names (unquoted true and false are booleans: quote the name)
# expect: 14:29: behavior.states.check.transitions.true: transition to a missing state 'true': not a state here nor an outcome of the container
# expect: 14:46: behavior.states.check.transitions.false: expected the name of a state or an outcome of the container (unquoted true and false are booleans: quote the name)
behavior:
  outcomes: [true, false]
  userdata: {n: 1}
  initial: check
  states:
    check:
      type: utility.decide
      parameters:
        cases: {"true": "n > 3"}
        otherwise: "false"
      transitions: {"true": "true", "false": false}
