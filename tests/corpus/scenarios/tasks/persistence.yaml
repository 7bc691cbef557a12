task:
  name: persistence
  patterns:
    - {ltl: "F G at_A1"}
