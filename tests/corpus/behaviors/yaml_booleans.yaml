# expect: 5:13: behavior.outcomes: expected a non-empty list of outcome names (YAML reads unquoted yes, no, on, off as booleans: quote the name)
# expect: 14:28: behavior.states.check.transitions.yes: transition to a missing state 'yes': not a state here nor an outcome of the container
# expect: 14:41: behavior.states.check.transitions.no: expected the name of a state or an outcome of the container (YAML reads unquoted yes, no, on, off as booleans: quote the name)
behavior:
  outcomes: [yes, no]
  userdata: {n: 1}
  initial: check
  states:
    check:
      type: utility.decide
      parameters:
        cases: {"yes": "n > 3"}
        otherwise: "no"
      transitions: {"yes": "yes", "no": no}
