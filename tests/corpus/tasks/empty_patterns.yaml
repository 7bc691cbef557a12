# expect: 4:13: task.patterns: expected a non-empty list of patterns
task:
  name: t
  patterns: []
