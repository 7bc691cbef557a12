# expect: 7:5: robot.labels.at_{r}: 'at_{r}' has a {parameter} but no 'for:'
robot:
  kind: tiago_base
  variables:
    loc: {domain: $regions, estimate: base.region}
  labels:
    at_{r}: "loc == 'x'"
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
