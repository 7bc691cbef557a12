# expect: 5:42: team[0].start: unknown region 'A9' (known: A1, A2, A3, F, S1, S2, home)
scenario: broken
world: {map: lab}
team:
  - {name: M1, robot: tiago_base, start: A9}
task: ../../../scenarios/tasks/phi1.yaml
