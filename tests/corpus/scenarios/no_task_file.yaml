# expect: 5:7: task: no task spec 'tasks/nothing.yaml'
scenario: broken
world: {map: lab}
team: [{name: M1, robot: tiago_base}]
task: tasks/nothing.yaml
