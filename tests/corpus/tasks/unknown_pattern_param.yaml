# expect: 5:44: task.patterns[0].colour: unknown parameter of visit (parameters: locations)
task:
  name: t
  patterns:
    - {pattern: visit, locations: [at_A1], colour: red}
