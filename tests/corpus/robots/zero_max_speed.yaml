# expect: 4:27: robot.components.max_speed: expected a positive number
robot:
  kind: tiago_base
  components: {max_speed: 0}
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
