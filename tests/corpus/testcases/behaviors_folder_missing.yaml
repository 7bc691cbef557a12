# expect: 3:13: behaviors[0]: no folder 'my_behaviors' (relative to this file)
test: broken
behaviors: [my_behaviors]
cases:
  - name: fine otherwise
    level: behavior
    behavior: sample_patrol
    expect: {outcome: done}
