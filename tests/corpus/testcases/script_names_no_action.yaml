# expect: 11:14: cases[0].script.goto_Z9: 'goto_Z9' matches no action of the robot (did you mean 'goto_F'?)
# expect: 11:49: cases[0].script.goto_A1[1]: 'landed' is not an outcome here; the outcomes: arrived, failed, preempted
test: broken
cases:
  - name: a script for an action the robot does not have
    level: policy
    robot: tiago_base
    scenario: ../../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: at_A1}
    script: {goto_Z9: failed, goto_A1: [failed, landed]}
    expect: {status: succeeded}
