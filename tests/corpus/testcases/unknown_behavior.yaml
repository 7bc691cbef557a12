# expect: 6:15: cases[0].behavior: unknown behaviour 'navigate' (did you mean 'navigate_to'?); known: assembly_step, check_need, check_station, load_item, navigate_to, sample_patrol, unload_item
test: broken
cases:
  - name: no such behaviour
    level: behavior
    behavior: navigate
    expect: {outcome: arrived}
