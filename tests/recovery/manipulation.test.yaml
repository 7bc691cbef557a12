# Recovery tests of the shipped behaviours that handle things: assembly_step (the HEBI
# arm: a collision backs off home, a failed grasp is tried once more), load_item and
# unload_item (the worker's handover, which times out), and the sample patrol.
test: manipulation
cases:
  - name: a pick grasps the part and is done
    level: behavior
    behavior: assembly_step
    parameters: {step: pick}
    substitute: {move: done, grasp: grasped}
    expect:
      outcome: done
      events:
        - {kind: state.exited, path: gripper, outcome: pick}
        - {kind: state.exited, path: grasp, outcome: grasped}
      absent: [state.retry, state.recovery]

  - name: a grasp that slips is tried once more
    level: behavior
    behavior: assembly_step
    parameters: {step: pick}
    substitute: {move: done, grasp: [failed, grasped]}
    expect:
      outcome: done
      events:
        - {kind: state.retry, path: grasp, outcome: failed, attempt: 1, times: 1}
        - {kind: state.exited, path: grasp, outcome: grasped}

  - name: a grasp that slips twice fails the step
    level: behavior
    behavior: assembly_step
    parameters: {step: pick}
    substitute: {move: done, grasp: failed}
    expect:
      outcome: failed
      events: [state.retry, {kind: state.exited, path: grasp, outcome: failed}]

  - name: a collision on the way backs off home, then fails the step
    level: behavior
    behavior: assembly_step
    parameters: {step: place}
    substitute: {move: collision, retreat: {outcome: done, after: 2}}
    expect:
      outcome: failed
      events:
        - {kind: state.recovery, path: move, outcome: collision, recovery: retreat}
        - {kind: state.exited, path: retreat, outcome: done}
      absent: [{kind: state.entered, path: release}]

  - name: the home step only moves
    level: behavior
    behavior: assembly_step
    parameters: {step: home}
    substitute: {move: done}
    expect:
      outcome: done
      events: [{kind: state.exited, path: gripper, outcome: none}]
      absent: [{kind: state.entered, path: grasp}, {kind: state.entered, path: release}]

  - name: on the real arm, a failed grasp is retried and the pick completes
    level: behavior
    behavior: assembly_step
    parameters: {step: pick}
    kind: hebi_station
    faults: {grasp_failed: 1}
    expect:
      outcome: done
      events:
        - {kind: world.fault, fault: grasp_failed}
        - {kind: state.retry, path: grasp}
        - {kind: state.exited, path: grasp, outcome: grasped}

  - name: on the real arm, a place with nothing in the gripper fails
    level: behavior
    behavior: assembly_step
    parameters: {step: place}
    kind: hebi_station
    expect:
      outcome: failed
      events:
        - {kind: state.exited, path: move, outcome: done}
        - {kind: log, path: release, message: "*nothing to release*"}
        - {kind: state.exited, path: release, outcome: failed}

  - name: a worker who does not come fails the load
    level: behavior
    behavior: load_item
    parameters: {item: pA1, station: A1}
    substitute: {wait: {outcome: timeout, after: 60}}
    expect:
      outcome: failed
      events: [{kind: state.exited, path: wait, outcome: timeout}]
      within: 61

  - name: the worker loads a ready product
    level: behavior
    behavior: load_item
    parameters: {item: pA1, station: A1}
    kind: tiago_base
    components: {start: A1}
    world: {products: {A1: {ready: true}}, handover: {delay: [3, 4]}}
    expect:
      outcome: loaded
      within: 5

  - name: nobody takes off what the robot does not carry
    level: behavior
    behavior: unload_item
    parameters: {item: pA2, station: F}
    kind: tiago_base
    components: {start: F}
    expect:
      outcome: failed
      events: [{kind: state.exited, path: wait, outcome: failed}]

  - name: the sample patrol counts its rounds
    level: behavior
    behavior: sample_patrol
    parameters: {rounds: 3, pause: 1.0}
    expect:
      outcome: done
      userdata: {count: 3}
      events:
        - {kind: state.exited, path: check, outcome: again}
        - {kind: state.exited, path: check, outcome: again}
        - {kind: state.exited, path: check, outcome: enough}
      within: 7
