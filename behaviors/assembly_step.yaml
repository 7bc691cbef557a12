behavior:
  name: assembly_step
  description: >
    One step of the pick-and-place assembly routine (paper Exp. III): the arm moves
    to the step's configuration, then picks (grasp, one retry) or places (release)
    the part; home only moves. The skill MDP labels the end of home after place
    with assembled_Ai.
  parameters:
    step: {type: str, description: "pick, place or home"}
  outcomes: [done, failed]
  initial: remember
  states:
    remember:
      type: utility.set
      parameters: {values: {step: $step}}
      transitions: {done: move}
    move:
      type: arm.move_to
      parameters: {configuration: $step}
      retry: {times: 0, on: [collision]}   # a collision stops the arm where it was free:
      recovery: retreat                    # back off home, then fail the step
      transitions: {done: gripper, collision: failed, failed: failed}
    retreat:
      type: arm.move_to
      parameters: {configuration: home}
      transitions: {done: failed, collision: failed, failed: failed}
    gripper:
      type: utility.decide
      parameters:
        cases: {pick: "step == 'pick'", place: "step == 'place'"}
        otherwise: none
      transitions: {pick: grasp, place: release, none: done}
    grasp:
      type: arm.grasp
      retry: {times: 1, on: [failed]}
      transitions: {grasped: done, failed: failed}
    release:
      type: arm.release
      transitions: {released: done, failed: failed}
