# expect: 8:5: cases[0].subsitute: unknown key (did you mean 'substitute'?) in a behavior case; expected one of name, level, description, seed, expect, behavior, parameters, userdata, substitute, timeout, kind, components, world, faults
test: broken
cases:
  - name: a misspelt key
    level: behavior
    behavior: navigate_to
    parameters: {region: A1}
    subsitute: {go: arrived}
    expect: {outcome: arrived}
