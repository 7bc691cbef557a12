# expect: 9:20: cases[0].option.goal: column 8: expected a proposition, a constant, '(' or a unary operator, got end of input
test: broken
cases:
  - name: a goal that does not parse
    level: policy
    robot: tiago_base
    scenario: ../../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: "at_A1 &"}
    expect: {status: succeeded}
