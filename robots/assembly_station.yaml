# The assembly station A1 as an agent (paper Exp. II): the worker's gesture camera.
# Its one skill observes the worker's supply need. Format: docs/skills.md.
robot:
  kind: assembly_station
  description: >
    Gesture camera at assembly station A1: the worker points at the indicator of the
    supplies needed (s1, s2) or makes no gesture when nothing is needed.
  components: {station: A1}
  variables:
    # the team's knowledge of the worker's need: unknown, none, s1, s2
    # supplies delivered answer the need the team knew of: it is unknown again
    need: {domain: [u, n, s1, s2], initial: u, shared: true, reset: iteration,
           forget_on: [delivered_A1_s1, delivered_A1_s2]}
  labels:
    at_A1: "true"  # the station agent is always at its station
    need_s1: "need == 's1'"
    need_s2: "need == 's2'"
    need_unknown: "need == 'u'"
  skills:
    check:
      behavior: check_need
      actions:
        check_need:
          params: {station: A1}
          precondition: "need == 'u'"
          duration: 2  # 20 camera frames
          effects:
            # prior of the worker's need (0.3 s1, 0.3 s2, 0.4 none), 3 % unreadable gestures
            - {p: 0.29, outcome: need_s1, set: {need: s1}}
            - {p: 0.29, outcome: need_s2, set: {need: s2}}
            - {p: 0.39, outcome: no_need, set: {need: n}}
            - {p: 0.03, outcome: failed}
