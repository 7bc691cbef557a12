# expect: 5:7: task.patterns[0].station: missing required parameter (assembly station, e.g. A1)
task:
  name: t
  patterns:
    - {pattern: check_and_deliver}
