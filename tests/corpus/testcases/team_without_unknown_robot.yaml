# expect: 8:15: cases[0].without[0]: no robot 'M3' in the scenario's team; its robots: M1, M2
test: broken
cases:
  - name: removes a robot the team does not have
    level: team
    scenario: ../../../scenarios/experiment1.yaml
    duration: 60
    without: [M3]
    expect: {task_holds: true}
