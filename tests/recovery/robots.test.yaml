# Recovery tests of the shipped robot files at the policy layer: each option runs on the
# robot's own skill MDP with scripted behaviour outcomes, and a failure climbs the
# executor's rungs -- retry the action, take another one, re-plan -- until the option
# fails to the task layer (option.failed).
test: robots
cases:
  - name: tiago reaches A1 when nothing fails
    level: policy
    robot: tiago_base
    scenario: ../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: at_A1}
    expect:
      status: succeeded
      state: {loc: A1}
      events: [{kind: executor.action, action: goto_A1, attempt: 1}]
      absent: [executor.retry, executor.alternative]

  - name: tiago retries a drive that failed once
    level: policy
    robot: tiago_base
    scenario: ../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: at_A1}
    script: {goto_A1: [failed, arrived]}
    expect:
      status: succeeded
      events:
        - {kind: executor.action, action: goto_A1, attempt: 1}
        - {kind: executor.retry, action: goto_A1, outcome: failed, attempt: 1, retries: 2}
        - {kind: executor.action, action: goto_A1, attempt: 2}
        - {kind: option.finished, status: succeeded}
      absent: [executor.alternative]

  - name: tiago drives around a drive that keeps failing, through another region
    level: policy
    robot: tiago_base
    scenario: ../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: at_A1}
    script: {goto_A1: [failed, failed, failed, arrived]}   # fails from home, not from elsewhere
    expect:
      status: succeeded
      state: {loc: A1}
      events:
        - {kind: executor.retry, action: goto_A1, attempt: 2}
        - {kind: executor.alternative, failed: goto_A1, action: "goto_*"}
        - {kind: executor.action, action: goto_A1, attempt: 1}
        - {kind: option.finished, status: succeeded}

  - name: tiago's option fails to the task layer when every way to A1 fails
    level: policy
    robot: tiago_base
    scenario: ../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: at_A1}
    script: {goto_*: failed}
    retries: 1
    expect:
      status: failed
      events:
        - executor.retry
        - executor.alternative
        - {kind: option.failed, reason: "*no other action can still reach the goal*"}

  - name: tiago delivers a product of A1 with a retried load
    level: policy
    robot: tiago_base
    scenario: ../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: delivered_F_A1}
    script: {check_A1: ready, load_pA1: [failed, loaded]}
    expect:
      status: succeeded
      events:
        - {kind: executor.action, action: check_A1}
        - {kind: executor.retry, action: load_pA1}
        - {kind: executor.action, action: unload_pA1_F}
      within: 120

  - name: a busy station ends the delivery option as a dead end
    level: policy
    robot: tiago_base
    scenario: ../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: delivered_F_A1}
    script: {check_A1: busy}
    expect:
      status: violated
      state: {status_A1: b}
      events: [{kind: option.finished, status: violated, reason: "dead end*"}]
      absent: [{kind: executor.action, action: load_pA1}, executor.replan]

  - name: the team learns A1 is busy while tiago drives there, and the option ends as a dead end
    level: policy
    robot: tiago_base
    scenario: ../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: delivered_F_A1}
    observe: [{at: 3, values: {status_A1: b}}]
    expect:
      status: violated
      events:
        - {kind: knowledge.observed, variable: status_A1, value: b}
        - {kind: option.finished, status: violated, reason: "dead end*"}

  - name: a drive cut short in another region is decided afresh from there
    level: policy
    robot: tiago_base
    scenario: ../../scenarios/experiment4.yaml
    start: {loc: home}
    option: {goal: at_A3}
    script: {goto_A3: [{outcome: failed, sense: {loc: A2}}, arrived]}
    expect:
      status: succeeded
      events:
        - {kind: executor.action, action: goto_A3, attempt: 1}
        - {kind: executor.action, action: goto_A3, attempt: 1}
      absent: [executor.retry]

  - name: a drive that ends where the option must not go violates it
    level: policy
    robot: tiago_base
    scenario: ../../scenarios/experiment4.yaml
    start: {loc: S1}
    option: {goal: at_A1, constraint: "!at_F"}
    script: {goto_A1: {outcome: failed, sense: {loc: F}}}
    expect:
      status: violated
      state: {loc: F}
      absent: [executor.retry, option.failed]

  - name: the HEBI station retries a failed pick and completes the assembly
    level: policy
    robot: hebi_station
    scenario: ../../scenarios/experiment4.yaml
    option: {goal: assembled_A1}
    script: {pick: [failed, done]}
    expect:
      status: succeeded
      state: {phase: home, assembled: "yes"}
      events:
        - {kind: executor.retry, action: pick}
        - {kind: executor.action, action: place}
        - {kind: executor.action, action: home}

  - name: a pick that keeps failing has no alternative and fails the option
    level: policy
    robot: hebi_station
    scenario: ../../scenarios/experiment4.yaml
    option: {goal: assembled_A1}
    script: {pick: failed}
    expect:
      status: failed
      state: {phase: home, assembled: "no"}
      events:
        - {kind: executor.retry, action: pick, attempt: 1}
        - {kind: executor.retry, action: pick, attempt: 2}
        - option.failed
      absent: [executor.alternative]

  - name: the assembly station retries an unreadable need
    level: policy
    robot: assembly_station
    scenario: ../../scenarios/experiment4.yaml
    option: {goal: "!need_unknown"}
    script: {check_need: [failed, need_s1]}
    expect:
      status: succeeded
      state: {need: s1}
      events: [{kind: executor.retry, action: check_need}]
