# expect: 16:26: robot.skills.navigate.actions.goto_{r}.duration.of: MobileBase.teleport is not a duration function; available: travel_time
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
          duration: {of: base.teleport, args: {origin: loc, goal: "{r}"}}
          effects:
            - {p: 0.9, outcome: arrived, set: {loc: "{r}"}}
            - {p: 0.1, outcome: failed}
