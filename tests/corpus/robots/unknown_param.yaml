# expect: 15:20: robot.skills.navigate.actions.goto_{r}.params.regoin: behaviour 'navigate_to' has no parameter 'regoin'
# expect: 15:19: robot.skills.navigate.actions.goto_{r}.params: behaviour 'navigate_to' needs parameter 'region'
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
          params: {regoin: "{r}"}
          precondition: "loc != '{r}'"
          duration: {of: base.travel_time, args: {origin: loc, goal: "{r}"}}
          effects:
            - {p: 0.9, outcome: arrived, set: {loc: "{r}"}}
            - {p: 0.1, outcome: failed}
