# expect: 6:1: extra: unknown top-level key (a task spec holds only 'task')
task:
  name: t
  patterns:
    - {pattern: visit, locations: [at_A1]}
extra: 1
