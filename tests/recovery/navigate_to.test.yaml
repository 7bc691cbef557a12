# Recovery tests of the shipped behaviour navigate_to (behaviors/navigate_to.yaml):
# a blocked path gets one recovery (back off, wait, go again); blocked again, it fails.
test: navigate_to
cases:
  - name: a clear path arrives without recovery
    level: behavior
    behavior: navigate_to
    parameters: {region: A1}
    substitute: {go: arrived}
    expect:
      outcome: arrived
      absent: [state.retry, state.recovery]

  - name: blocked once, backs off and arrives on the second try
    level: behavior
    behavior: navigate_to
    parameters: {region: A1}
    substitute:
      go: blocked
      back_off: {outcome: done, after: 10}
      go_again: arrived
    expect:
      outcome: arrived
      events:
        - {kind: state.exited, path: go, outcome: blocked}
        - {kind: state.recovery, path: go, recovery: back_off, attempts: 0}
        - {kind: state.exited, path: back_off, outcome: done}
        - {kind: state.exited, path: go_again, outcome: arrived}
      within: 11

  - name: blocked again after the recovery, the skill fails to the policy layer
    level: behavior
    behavior: navigate_to
    parameters: {region: F}
    substitute: {go: blocked, back_off: done, go_again: blocked}
    expect:
      outcome: failed
      events:
        - {kind: state.recovery, path: go}
        - {kind: state.exited, path: go_again, outcome: blocked}

  - name: a back-off that cannot be driven fails the skill
    level: behavior
    behavior: navigate_to
    parameters: {region: A2}
    substitute: {go: blocked, back_off: failed}
    expect:
      outcome: failed
      absent: [{kind: state.entered, path: go_again}]

  - name: an unreachable goal fails at once, without recovery
    level: behavior
    behavior: navigate_to
    parameters: {region: A3}
    substitute: {go: failed}
    expect:
      outcome: failed
      absent: [state.recovery]

  - name: on the real base, a short blockage is backed off from and driven past
    level: behavior
    behavior: navigate_to
    parameters: {region: A1}
    kind: tiago_base
    components: {start: home}
    world: {blockage: {duration: [12, 14]}}
    faults: {navigation_blocked: 1}
    expect:
      outcome: arrived
      events:
        - {kind: world.fault, fault: navigation_blocked}
        - {kind: state.exited, path: go, outcome: blocked}
        - {kind: state.recovery, path: go, recovery: back_off}
        - {kind: state.exited, path: back_off, outcome: done}
        - {kind: state.exited, path: go_again, outcome: arrived}

  - name: on the real base, a blockage that outlasts the recovery fails the skill
    level: behavior
    behavior: navigate_to
    parameters: {region: A1}
    kind: tiago_base
    components: {start: home}
    world: {blockage: {duration: [100, 120]}}
    faults: {navigation_blocked: 1}
    expect:
      outcome: failed
      events:
        - {kind: state.recovery, path: go}
        - {kind: state.exited, path: go_again, outcome: blocked}

  - name: the goto state reports a blocked path as blocked
    level: state
    state: nav.goto
    parameters: {region: F}
    kind: tiago_base
    faults: {navigation_blocked: 1}
    expect:
      outcome: blocked
      events: [{kind: world.fault, fault: navigation_blocked}]

  - name: the goto state fails on a region the map does not have
    level: state
    state: nav.goto
    parameters: {region: nowhere}
    kind: tiago_base
    expect:
      outcome: failed
      within: 1
