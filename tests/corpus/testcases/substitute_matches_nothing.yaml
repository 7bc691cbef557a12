# expect: 8:18: cases[0].substitute.drive: 'drive' matches no state of navigate_to (outside states already substituted); its states: go, back_off, go_again
test: broken
cases:
  - name: a pattern that names no state
    level: behavior
    behavior: navigate_to
    parameters: {region: A1}
    substitute: {drive: arrived}
    expect: {outcome: arrived}
