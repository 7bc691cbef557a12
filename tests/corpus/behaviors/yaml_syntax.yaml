# expect: 4:10: (document): YAML syntax error: did not find expected ',' or ']'
behavior:
  outcomes: [done
  initial: a
