behavior:
  name: load_item
  description: >
    The worker at the station puts the item on the robot by hand (paper Exp. I, II);
    the robot waits for it, and fails the skill if no one comes in time.
  parameters:
    item: {type: str, description: "the item as the robot's model names it: pA1, s1, ..."}
    station: {type: str, description: "where the robot stands: A1, A2, A3, S1, S2"}
  outcomes: [loaded, failed]
  initial: wait
  states:
    wait:
      type: worker.wait_load
      parameters: {item: $item, station: $station, timeout: 60.0}
      transitions: {loaded: loaded, timeout: failed, failed: failed}
