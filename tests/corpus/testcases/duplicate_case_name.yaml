# expect: 5:12: cases[1].name: duplicate case name (first at cases[0])
test: broken
cases:
  - {name: twice, level: behavior, behavior: sample_patrol, expect: {outcome: done}}
  - {name: twice, level: behavior, behavior: sample_patrol, expect: {outcome: done}}
