# expect: 5:29: robot.variables.loc.estimat: unknown key (did you mean 'estimate'?); expected one of: for, domain, initial, shared, reset, forget_on, transient, estimate
robot:
  kind: tiago_base
  variables:
    loc: {domain: $regions, estimat: base.region}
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
