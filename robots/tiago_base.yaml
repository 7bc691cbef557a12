# TIAGo Base mobile robot of the paper's Experiments I, II and IV: S_map x S_carry x S_status.
# The format is explained in docs/skills.md.
robot:
  kind: tiago_base
  description: >
    Mobile base that checks assembly stations for finished products with its LIDAR,
    transports products to the final location F and supplies from S1/S2 to the stations.
  variables:
    # the region the base stands in; between regions the model keeps the last one
    loc: {domain: [home, A1, A2, A3, F, S1, S2], initial: home, estimate: base.region}
    carry: {domain: [n, pA1, pA2, pA3, s1, s2], initial: n}
    # what the team knows of each station: unknown, busy, product ready
    # (l: its product is loaded and on its way to F -- still owed, so nobody re-checks)
    status_{s}: {for: {s: [A1, A2, A3]}, domain: [u, b, r, l], initial: u, shared: true, reset: iteration}
    # what was unloaded by the last action; cleared by the next successful action
    delivered:
      domain: [none, F_A1, F_A2, F_A3, A1_s1, A1_s2, A2_s1, A2_s2, A3_s1, A3_s2]
      initial: none
      transient: true
  labels:
    at_{r}: {for: {r: loc}, when: "loc == '{r}'"}
    "{s}_unknown": {for: {s: [A1, A2, A3]}, when: "status_{s} == 'u'"}
    "{s}_ready": {for: {s: [A1, A2, A3]}, when: "status_{s} in ['r', 'l']"}
    delivered_F_{s}: {for: {s: [A1, A2, A3]}, when: "delivered == 'F_{s}'"}
    delivered_{s}_s{k}: {for: {s: [A1, A2, A3], k: [1, 2]}, when: "delivered == '{s}_s{k}'"}
  skills:
    navigate:
      behavior: navigate_to
      preemptible: false  # a base stopped between regions is nowhere the model can say
      actions:
        goto_{target}:
          for: {target: loc}
          params: {region: "{target}"}
          precondition: "loc != '{target}'"
          duration: {of: base.travel_time, args: {origin: loc, goal: "{target}"}}
          effects:
            - {p: 0.97, outcome: arrived, set: {loc: "{target}"}}
            - {p: 0.03, outcome: failed}
    check:
      behavior: check_station
      actions:
        check_{s}:
          for: {s: [A1, A2, A3]}
          params: {station: "{s}"}
          precondition: "loc == '{s}' and status_{s} == 'u'"
          duration: 5  # ten scans 0.5 s apart
          effects:
            - {p: 0.3, outcome: ready, set: {"status_{s}": r}}
            - {p: 0.68, outcome: busy, set: {"status_{s}": b}}
            - {p: 0.02, outcome: failed}
    load:
      behavior: load_item
      actions:
        load_p{s}:
          for: {s: [A1, A2, A3]}
          params: {item: "p{s}", station: "{s}"}
          precondition: "loc == '{s}' and carry == 'n' and status_{s} == 'r'"
          duration: 7  # the worker's handover
          effects:
            # the product leaves the station on this robot: known, and still owed
            - {p: 0.98, outcome: loaded, set: {carry: "p{s}", "status_{s}": l}}
            - {p: 0.02, outcome: failed}
        load_s{k}:
          for: {k: [1, 2]}
          params: {item: "s{k}", station: "S{k}"}
          precondition: "loc == 'S{k}' and carry == 'n'"
          duration: 7
          effects:
            - {p: 0.98, outcome: loaded, set: {carry: "s{k}"}}
            - {p: 0.02, outcome: failed}
    unload:
      behavior: unload_item
      actions:
        unload_p{s}:
          for: {s: [A1, A2, A3]}
          params: {item: "p{s}", station: F}
          precondition: "loc == 'F' and carry == 'p{s}'"
          duration: 7
          effects:
            # delivered: the station's next product is not known yet
            - {p: 0.98, outcome: unloaded, set: {carry: n, delivered: "F_{s}", "status_{s}": u}}
            - {p: 0.02, outcome: failed}
        unload_s{k}_{s}:
          for: {s: [A1, A2, A3], k: [1, 2]}
          params: {item: "s{k}", station: "{s}"}
          precondition: "loc == '{s}' and carry == 's{k}'"
          duration: 7
          effects:
            - {p: 0.98, outcome: unloaded, set: {carry: n, delivered: "{s}_s{k}"}}
            - {p: 0.02, outcome: failed}
