# A scenario whose run section YAML allows but no run can have: an endless duration, a negative seed.
scenario: endless
world: {map: lab}
team:
  - {name: M1, robot: tiago_base, start: home}
task: ../../../../scenarios/tasks/phi1.yaml
run: {duration: .inf, seed: -3}
