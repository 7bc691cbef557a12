# expect: 9:14: cases[0].faults.navigation_blockd: unknown fault (did you mean 'navigation_blocked'?); known: navigation_blocked, grasp_failed, missed_detection
test: broken
cases:
  - name: a fault that does not exist
    level: behavior
    behavior: navigate_to
    parameters: {region: A1}
    kind: tiago_base
    faults: {navigation_blockd: 1}
    expect: {outcome: arrived}
