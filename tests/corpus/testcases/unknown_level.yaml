# expect: 5:12: cases[0].level: expected 'level': one of state, behavior, policy, team (did you mean 'behavior'?)
test: broken
cases:
  - name: a level that does not exist
    level: behaviour
    behavior: navigate_to
    expect: {outcome: arrived}
