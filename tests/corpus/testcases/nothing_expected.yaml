# expect: 7:13: cases[0].expect: expect nothing? name at least one expectation: outcome, userdata, within, events, any_order, absent
test: broken
cases:
  - name: expects nothing
    level: behavior
    behavior: sample_patrol
    expect: {}
