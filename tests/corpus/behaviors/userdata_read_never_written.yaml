# expect: 7:7: behavior.states.check: userdata key 'count' is read but never written (not an input key of the behaviour, not in its userdata, no state outputs it)
behavior:
  outcomes: [many, few]
  initial: check
  states:
    check:
      type: utility.decide
      parameters:
        cases: {many: "count > 3"}
        otherwise: few
      transitions: {many: many, few: few}
