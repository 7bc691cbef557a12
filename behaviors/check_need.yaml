behavior:
  name: check_need
  description: >
    Ask the station's camera whether the worker points at a supply indicator (paper
    sections 3.1.3, 4.1). A gesture must hold over consecutive frames; when the worker
    was hardly seen the need stays unknown, so the camera looks once more, then fails.
  parameters:
    station: {type: str, description: "the assembly station whose worker is watched"}
  outcomes: [need_s1, need_s2, no_need, failed]
  initial: watch
  states:
    watch:
      type: perception.gesture
      parameters: {station: $station, supplies: [s1, s2], frames: 20, consecutive: 5}
      retry: {times: 1, on: [unknown]}
      transitions: {need_s1: need_s1, need_s2: need_s2, no_need: no_need, unknown: failed, failed: failed}
