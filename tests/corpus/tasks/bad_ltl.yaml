# expect: 5:12: task.patterns[0].ltl: LTL syntax error at column 8 of the formula: expected a proposition, a constant, '(' or a unary operator, got end of input
task:
  name: t
  patterns:
    - ltl: "G (a -> "
