# expect: 6:12: cases[0].state: unknown state type 'nav.go_to' (did you mean 'nav.goto'?)
test: broken
cases:
  - name: no such state type
    level: state
    state: nav.go_to
    parameters: {region: A1}
    expect: {outcome: arrived}
