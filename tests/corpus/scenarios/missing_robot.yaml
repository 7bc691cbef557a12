# expect: 5:23: team[0].robot: no robot description 'spot_dog'
scenario: broken
world: {map: lab}
team:
  - {name: M1, robot: spot_dog}
task: ../../../scenarios/tasks/phi1.yaml
