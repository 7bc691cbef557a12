# expect: 7:17: behavior.states.go.behavior: unknown behaviour 'fly_to_the_moon'
behavior:
  outcomes: [done, failed]
  initial: go
  states:
    go:
      behavior: fly_to_the_moon
      transitions: {arrived: done, failed: failed}
