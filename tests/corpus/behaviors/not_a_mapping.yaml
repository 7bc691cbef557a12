# expect: 2:11: behavior: expected a mapping with outcomes, initial and states
behavior: [outcomes, states]
