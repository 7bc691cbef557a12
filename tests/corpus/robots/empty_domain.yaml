# expect: 5:19: robot.variables.loc.domain: expected a non-empty list of value names (quote numbers)
robot:
  kind: tiago_base
  variables:
    loc: {domain: [], estimate: base.region}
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
