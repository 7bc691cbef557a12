# expect: 9:20: cases[0].option.goal: the robot has no proposition 'A1_readdy' (did you mean 'A1_ready'?); its propositions: at_A1, at_A2, at_A3, at_F, at_S1, at_S2, at_home, A1_unknown, A2_unknown, A3_unknown, A1_ready, A2_ready, A3_ready, delivered_F_A1, delivered_F_A2, delivered_F_A3, delivered_A1_s1, delivered_A1_s2, delivered_A2_s1, delivered_A2_s2, delivered_A3_s1, delivered_A3_s2
test: broken
cases:
  - name: a goal over a proposition the robot does not have
    level: policy
    robot: tiago_base
    scenario: ../../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: "at_A1 & A1_readdy"}
    expect: {status: succeeded}
