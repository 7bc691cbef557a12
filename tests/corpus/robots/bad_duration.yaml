# expect: 16:21: robot.skills.navigate.actions.goto_{r}.duration: a duration must be a positive number of seconds
robot:
  kind: tiago_base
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
          duration: -3
          effects:
            - {p: 0.9, outcome: arrived, set: {loc: "{r}"}}
            - {p: 0.1, outcome: failed}
