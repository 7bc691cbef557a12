# expect: 4:5: cases[0]: missing required parameter 'region' of behaviour 'navigate_to'
test: broken
cases:
  - name: the behaviour needs its region
    level: behavior
    behavior: navigate_to
    substitute: {go: arrived}
    expect: {outcome: arrived}
