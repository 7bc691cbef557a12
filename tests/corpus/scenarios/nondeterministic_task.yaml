# expect: 5:7: task: the task's automaton is not deterministic (an ltl: item such as 'F G p'); a team can only run tasks whose progress is deterministic
scenario: broken
world: {map: lab}
team: [{name: M1, robot: tiago_base}]
task: tasks/persistence.yaml
