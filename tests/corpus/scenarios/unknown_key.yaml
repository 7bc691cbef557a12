# expect: 5:1: colour: unknown key; expected one of: scenario, description, world, team, task, run, behaviors, compare
scenario: broken
world: {map: lab}
team: [{name: M1, robot: tiago_base}]
colour: blue
task: ../../../scenarios/tasks/phi1.yaml
