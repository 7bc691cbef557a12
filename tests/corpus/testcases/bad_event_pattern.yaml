# expect: 9:16: cases[0].expect.events[0]: expected an event kind, or a mapping with 'kind' and data to match (path, source and data keys)
test: broken
cases:
  - name: an event pattern without a kind
    level: behavior
    behavior: sample_patrol
    expect:
      outcome: done
      events: [{path: check, outcome: enough}]
