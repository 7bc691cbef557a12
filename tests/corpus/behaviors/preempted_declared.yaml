# expect: 3:13: behavior.outcomes: 'preempted' is implicit; do not declare it
behavior:
  outcomes: [done, preempted]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: done}
