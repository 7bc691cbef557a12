# expect: 11:17: behavior.states.back.behavior: behaviour embeds itself: cycle_b -> cycle_a -> cycle_b
behavior:
  outcomes: [done]
  initial: wait
  states:
    wait:
      type: utility.wait
      parameters: {duration: 1}
      transitions: {done: back}
    back:
      behavior: cycle_a
      transitions: {done: done}
