# expect: 4:16: robot.components.max_sped: unknown component setting 'max_sped' (did you mean 'max_speed'?); known: max_acceleration, max_speed, radius, scan_dropout, scan_noise, scan_rays, start
robot:
  kind: tiago_base
  components: {max_sped: 1}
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
