# TIAGo Base mobile robot of the paper's Experiments I, II and IV: S_map x S_carry x S_status.
# The format is explained in docs/skills.md.
robot:
  kind: tiago_base
  description: >
    Mobile base that checks assembly stations for finished products with its LIDAR,
    transports products to the task's targets and supplies from their pick-up regions to the stations.
  # Written for any world: $regions, $stations, $targets and $supplies are the scenario's
  # (the map's regions, its stations, the task's delivery targets, supply -> pick-up region).
  variables:
    # the region the base stands in (its start, else the first region); between regions
    # the model keeps the last one
    loc: {domain: $regions, estimate: base.region}
    carry:
      domain: [n, {for: {s: $stations}, value: "p{s}"}, {for: {k: $supplies}, value: "{k}"}]
      initial: n
    # what the team knows of each station: unknown, busy, product ready
    # (l: its product is loaded and on its way to a target -- still owed, so nobody re-checks)
    status_{s}: {for: {s: $stations}, domain: [u, b, r, l], initial: u, shared: true, reset: iteration}
    # what was unloaded by the last action; cleared by the next successful action
    delivered:
      domain: [none, {for: {t: $targets, s: $stations}, value: "{t}_{s}"},
               {for: {s: $stations, k: $supplies}, value: "{s}_{k}"}]
      initial: none
      transient: true
  labels:
    at_{r}: {for: {r: loc}, when: "loc == '{r}'"}
    "{s}_unknown": {for: {s: $stations}, when: "status_{s} == 'u'"}
    "{s}_ready": {for: {s: $stations}, when: "status_{s} in ['r', 'l']"}
    delivered_{t}_{s}: {for: {t: $targets, s: $stations}, when: "delivered == '{t}_{s}'"}
    delivered_{s}_{k}: {for: {s: $stations, k: $supplies}, when: "delivered == '{s}_{k}'"}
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
          for: {s: $stations}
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
          for: {s: $stations}
          params: {item: "p{s}", station: "{s}"}
          precondition: "loc == '{s}' and carry == 'n' and status_{s} == 'r'"
          duration: 7  # the worker's handover
          effects:
            # the product leaves the station on this robot: known, and still owed
            - {p: 0.98, outcome: loaded, set: {carry: "p{s}", "status_{s}": l}}
            - {p: 0.02, outcome: failed}
        load_{k}:
          for: {k: $supplies}
          params: {item: "{k}", station: "{k.value}"}
          precondition: "loc == '{k.value}' and carry == 'n'"
          duration: 7
          effects:
            - {p: 0.98, outcome: loaded, set: {carry: "{k}"}}
            - {p: 0.02, outcome: failed}
    unload:
      behavior: unload_item
      actions:
        unload_p{s}_{t}:
          for: {s: $stations, t: $targets}
          params: {item: "p{s}", station: "{t}"}
          precondition: "loc == '{t}' and carry == 'p{s}'"
          duration: 7
          effects:
            # delivered: the station's next product is not known yet
            - {p: 0.98, outcome: unloaded, set: {carry: n, delivered: "{t}_{s}", "status_{s}": u}}
            - {p: 0.02, outcome: failed}
        unload_{k}_{s}:
          for: {s: $stations, k: $supplies}
          params: {item: "{k}", station: "{s}"}
          precondition: "loc == '{s}' and carry == '{k}'"
          duration: 7
          effects:
            - {p: 0.98, outcome: unloaded, set: {carry: n, delivered: "{s}_{k}"}}
            - {p: 0.02, outcome: failed}
