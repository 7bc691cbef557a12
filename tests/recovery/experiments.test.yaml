# Recovery tests of the paper's experiments at the team layer: faults injected into a
# robot's components, or a robot taken out of the team, and the task must still hold on
# the recorded trace, with a failed option re-awarded to another robot.
test: experiments
cases:
  - name: M1's paths stay blocked, its options fail and M2 takes the station over
    level: team
    scenario: ../../scenarios/experiment1.yaml
    duration: 400
    world: {blockage: {duration: [300, 400]}}   # what blocks M1 stays
    run: {retries: 0}
    faults: {robots: {M1: {navigation_blocked: 1.0}}}
    expect:
      task_holds: true
      reawarded: {from: M1, within: 5}
      events:
        - {kind: world.fault, robot: M1, fault: navigation_blocked}
        - {kind: state.recovery, source: M1, path: go}
        - {kind: executor.alternative, source: M1}
        - {kind: option.failed, source: M1}
        - {kind: auction.award, source: M2}

  - name: without M2, M1 alone still completes Experiment I
    level: team
    scenario: ../../scenarios/experiment1.yaml
    duration: 100
    without: [M2]
    expect:
      task_holds: true
      iterations: 1
      absent: [{kind: auction.award, source: M2}]

  - name: without M1, M2 and the station still supply Experiment II
    level: team
    scenario: ../../scenarios/experiment2.yaml
    duration: 30
    without: [M1]
    expect:
      task_holds: true
      iterations: 1

  - name: the HEBI station's slipping grasps are retried inside Experiment III
    level: team
    scenario: ../../scenarios/experiment3.yaml
    duration: 30
    faults: {robots: {AS: {grasp_failed: 0.5}}}
    seed: 2
    expect:
      task_holds: true
      iterations: 1
      events:
        - {kind: world.fault, robot: AS, fault: grasp_failed}
        - {kind: state.retry, source: AS, path: grasp}

  - name: Experiment IV with every fault at 20 % climbs the ladder and the task holds
    level: team
    scenario: ../../scenarios/experiment4_faults.yaml
    duration: 150
    expect:
      task_holds: true
      iterations: 1
      any_order:
        - {kind: world.fault, fault: navigation_blocked}
        - {kind: world.fault, fault: missed_detection}
        - state.retry
        - executor.retry

  - name: without the HEBI station nobody can assemble, and the team refuses the task
    level: team
    scenario: ../../scenarios/experiment4.yaml
    duration: 10
    without: [AS]
    expect:
      infeasible: true
      absent: [auction.bid, option.started]
