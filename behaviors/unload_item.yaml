behavior:
  name: unload_item
  description: >
    The worker at the station takes the item off the robot by hand; the robot waits
    for it, and fails the skill if no one comes in time.
  parameters:
    item: {type: str, description: "the item the robot carries: pA1, s1, ..."}
    station: {type: str, description: "where the robot stands: F for products, A1.. for supplies"}
  outcomes: [unloaded, failed]
  initial: wait
  states:
    wait:
      type: worker.wait_unload
      parameters: {item: $item, station: $station, timeout: 60.0}
      transitions: {unloaded: unloaded, timeout: failed, failed: failed}
