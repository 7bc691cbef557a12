# expect: 3:9: task.name: expected text
task:
  name: [t]
  patterns:
    - {pattern: visit, locations: [at_A1]}
