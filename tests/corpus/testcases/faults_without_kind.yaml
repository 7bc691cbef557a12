# expect: 8:5: cases[0].faults: 'faults' needs 'kind': the robot kind whose components run the case
test: broken
cases:
  - name: faults need components
    level: behavior
    behavior: navigate_to
    parameters: {region: A1}
    faults: {navigation_blocked: 1}
    expect: {outcome: arrived}
