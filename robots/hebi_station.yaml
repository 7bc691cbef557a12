# Station A1 with the HEBI A-2085-06 arm (paper Exp. III and IV): the pick-and-place
# assembly routine plus the worker's gesture camera. Format: docs/skills.md.
robot:
  kind: hebi_station
  description: >
    HEBI arm at assembly station A1 running a pick -> place -> home routine, and the
    gesture camera that observes the worker's supply need once the routine is done.
    The arm may begin the next product's routine early, but completes one per iteration.
  components: {station: A1}
  variables:
    # supplies delivered answer the need the team knew of: it is unknown again
    need: {domain: [u, n, s1, s2], initial: u, shared: true, reset: iteration,
           forget_on: [delivered_A1_s1, delivered_A1_s2]}
    # where the arm is in its pick -> place -> home routine. Not reset: the arm may pick
    # and place the next part while this iteration is still open (paper Fig. 15, marker 1)
    phase: {domain: [home, picked, placed], initial: home}
    # this iteration's product is assembled. Each task iteration needs a new assembly
    # (paper Exp. III: the need of the *next* product), so the team resets it with the
    # iteration; the routine's last step may only complete a product not assembled yet
    assembled: {domain: ["no", "yes"], initial: "no", shared: true, reset: iteration}
  labels:
    at_A1: "true"
    need_s1: "need == 's1'"
    need_s2: "need == 's2'"
    need_unknown: "need == 'u'"
    assembled_A1: "assembled == 'yes'"
  skills:
    check:
      behavior: check_need
      actions:
        check_need:
          params: {station: A1}
          precondition: "need == 'u'"
          duration: 2  # 20 camera frames
          effects:
            - {p: 0.29, outcome: need_s1, set: {need: s1}}
            - {p: 0.29, outcome: need_s2, set: {need: s2}}
            - {p: 0.39, outcome: no_need, set: {need: n}}
            - {p: 0.03, outcome: failed}
    assemble:
      behavior: assembly_step
      actions:
        pick:
          params: {step: pick}
          precondition: "phase == 'home'"
          duration: [{of: arm.move_time, args: {a: home, b: pick}}, {of: gripper.actuation_time}]
          effects:
            - {p: 0.95, outcome: done, set: {phase: picked}}
            - {p: 0.05, outcome: failed}
        place:
          params: {step: place}
          precondition: "phase == 'picked'"
          duration: [{of: arm.move_time, args: {a: pick, b: place}}, {of: gripper.actuation_time}]
          effects:
            - {p: 0.98, outcome: done, set: {phase: placed}}
            - {p: 0.02, outcome: failed}
        home:
          params: {step: home}
          # one product per iteration: the next one is completed in the next iteration
          precondition: "phase == 'placed' and assembled == 'no'"
          duration: {of: arm.move_time, args: {a: place, b: home}}
          effects:
            - {p: 0.99, outcome: done, set: {phase: home, assembled: "yes"}}
            - {p: 0.01, outcome: failed}
