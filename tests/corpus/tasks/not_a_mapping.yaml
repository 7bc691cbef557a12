# expect: 2:7: task: expected a mapping with 'patterns'
task: [1, 2]
