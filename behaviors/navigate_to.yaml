behavior:
  name: navigate_to
  description: >
    Drive to a region of the map (paper sections 3.2, 7.1). A blocked path gets one
    recovery: back off to a waypoint on the path just driven, wait for the way to
    clear, try again; blocked again, the skill fails and the policy layer takes over.
  parameters:
    region: {type: str, description: "a region of the map: A1, A2, A3, F, S1, S2, home"}
  outcomes: [arrived, failed]
  initial: go
  states:
    go:
      type: nav.goto
      parameters: {region: $region}
      retry: {times: 0, on: [blocked]}
      recovery: back_off
      transitions: {arrived: arrived, blocked: failed, failed: failed}
      autonomy: {arrived: low}   # an operator at autonomy "off" confirms each arrival
    back_off:
      type: nav.recovery_waypoint
      parameters: {distance: 1.0, wait: 10.0}
      transitions: {done: go_again, failed: failed}
    go_again:
      type: nav.goto
      parameters: {region: $region}
      transitions: {arrived: arrived, blocked: failed, failed: failed}
      autonomy: {arrived: low}
