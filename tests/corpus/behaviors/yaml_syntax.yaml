# expect: 4:10: (document): YAML syntax error: expected ',' or ']', but got ':'
behavior:
  outcomes: [done
  initial: a
