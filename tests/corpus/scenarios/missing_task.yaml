# expect: 2:1: (document): missing required key 'task'
scenario: broken
world: {map: lab}
team: [{name: M1, robot: tiago_base}]
