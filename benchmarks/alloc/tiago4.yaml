# robots/tiago_base.yaml for four stations and no supplies (benchmarks/alloc/lab4.yaml).
robot:
  kind: tiago_base
  description: >
    Mobile base that checks assembly stations for finished products with its LIDAR,
    transports products to the final location F.
  variables:
    # the region the base stands in; between regions the model keeps the last one
    loc: {domain: [home, A1, A2, A3, A4, F], initial: home, estimate: base.region}
    carry: {domain: [n, pA1, pA2, pA3, pA4], initial: n}
    # what the team knows of each station: unknown, busy, product ready
    # (l: its product is loaded and on its way to F -- still owed, so nobody re-checks)
    status_{s}: {for: {s: [A1, A2, A3, A4]}, domain: [u, b, r, l], initial: u, shared: true, reset: iteration}
    # what was unloaded by the last action; cleared by the next successful action
    delivered:
      domain: [none, F_A1, F_A2, F_A3, F_A4]
      initial: none
      transient: true
  labels:
    at_{r}: {for: {r: loc}, when: "loc == '{r}'"}
    "{s}_unknown": {for: {s: [A1, A2, A3, A4]}, when: "status_{s} == 'u'"}
    "{s}_ready": {for: {s: [A1, A2, A3, A4]}, when: "status_{s} in ['r', 'l']"}
    delivered_F_{s}: {for: {s: [A1, A2, A3, A4]}, when: "delivered == 'F_{s}'"}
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
          for: {s: [A1, A2, A3, A4]}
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
          for: {s: [A1, A2, A3, A4]}
          params: {item: "p{s}", station: "{s}"}
          precondition: "loc == '{s}' and carry == 'n' and status_{s} == 'r'"
          duration: 7  # the worker's handover
          effects:
            # the product leaves the station on this robot: known, and still owed
            - {p: 0.98, outcome: loaded, set: {carry: "p{s}", "status_{s}": l}}
            - {p: 0.02, outcome: failed}
    unload:
      behavior: unload_item
      actions:
        unload_p{s}:
          for: {s: [A1, A2, A3, A4]}
          params: {item: "p{s}", station: F}
          precondition: "loc == 'F' and carry == 'p{s}'"
          duration: 7
          effects:
            # delivered: the station's next product is not known yet
            - {p: 0.98, outcome: unloaded, set: {carry: n, delivered: "F_{s}", "status_{s}": u}}
            - {p: 0.02, outcome: failed}
