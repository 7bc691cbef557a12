# expect: 6:12: team[1].name: duplicate robot name 'M1' (first at team[0])
scenario: broken
world: {map: lab}
team:
  - {name: M1, robot: tiago_base}
  - {name: M1, robot: tiago_base}
task: ../../../scenarios/tasks/phi1.yaml
