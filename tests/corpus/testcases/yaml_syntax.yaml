# expect: 5:1: (document): YAML syntax error: did not find expected ',' or ']'
test: broken
cases:
  - name: [unclosed
