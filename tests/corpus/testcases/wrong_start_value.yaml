# expect: 9:18: cases[0].start.loc: 'A9' is not in the domain of loc (A1, A2, A3, F, S1, S2, home)
# expect: 11:48: cases[0].expect.state.carry: 'pA9' is not in the domain of carry (n, pA1, pA2, pA3, s1, s2)
test: broken
cases:
  - name: a start region the model does not have
    level: policy
    robot: tiago_base
    scenario: ../../../scenarios/experiment4.yaml
    start: {loc: A9}
    option: {goal: at_A1}
    expect: {status: succeeded, state: {carry: pA9}}
