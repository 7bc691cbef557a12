# expect: 2:1: (document): a test file has the top-level keys 'test' (its name) and 'cases'
cases:
  - {name: x, level: behavior, behavior: sample_patrol, expect: {outcome: done}}
