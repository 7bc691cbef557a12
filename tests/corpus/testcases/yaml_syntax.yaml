# expect: 5:1: (document): YAML syntax error: expected ',' or ']', but got '<stream end>'
test: broken
cases:
  - name: [unclosed
