# expect: 6:17: run.duration: expected a positive number of seconds, got -5
scenario: broken
world: {map: lab}
team: [{name: M1, robot: tiago_base}]
task: ../../../scenarios/tasks/phi1.yaml
run: {duration: -5}
