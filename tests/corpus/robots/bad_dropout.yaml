# expect: 4:30: robot.components.scan_dropout: expected a probability, at least 0 and below 1
robot:
  kind: tiago_base
  components: {scan_dropout: 1.5}
  variables:
    loc: {domain: $regions, estimate: base.region}
  labels:
    at_{r}: {for: {r: loc}, when: "loc == '{r}'"}
  skills:
    navigate:
      behavior: navigate_to
      actions:
        goto_{r}:
          for: {r: loc}
          params: {region: "{r}"}
          precondition: "loc != '{r}'"
          duration: {of: base.travel_time, args: {origin: loc, goal: "{r}"}}
          effects:
            - {p: 0.9, outcome: arrived, set: {loc: "{r}"}}
            - {p: 0.1, outcome: failed}
