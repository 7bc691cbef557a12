# expect: 4:5: cases[0]: missing required key 'duration' of a team case
test: broken
cases:
  - name: a team case runs for a while
    level: team
    scenario: ../../../scenarios/experiment1.yaml
    expect: {task_holds: true}
