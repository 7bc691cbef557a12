# expect: 4:3: task.patern: unknown key (did you mean 'patterns'?); expected one of: description, name, patterns
task:
  name: t
  patern: []
  patterns:
    - {pattern: visit, locations: [at_A1]}
