# expect: 9:31: cases[0].substitute.go[1].outcome: 'arrivd' is not an outcome here (did you mean 'arrived'?); the outcomes: arrived, blocked, failed, preempted
test: broken
cases:
  - name: an outcome the state does not have
    level: behavior
    behavior: navigate_to
    parameters: {region: A1}
    substitute:
      go: [blocked, {outcome: arrivd, after: 2}]
    expect: {outcome: arrived}
