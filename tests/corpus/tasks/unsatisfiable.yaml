# expect: 5:5: task.patterns: the task can never be satisfied: no run fulfils G a, F !a together
task:
  name: t
  patterns:
    - ltl: "G a"
    - ltl: "F !a"
