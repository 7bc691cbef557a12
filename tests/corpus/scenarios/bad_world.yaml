# expect: 3:38: world.faults.navigation_blocked: expected a probability between 0 and 1
scenario: broken
world: {faults: {navigation_blocked: 3}}
team: [{name: M1, robot: tiago_base}]
task: ../../../scenarios/tasks/phi1.yaml
