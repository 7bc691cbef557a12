# expect: 7:17: behavior.states.other.behavior: behaviour embeds itself: cycle_a -> cycle_b -> cycle_a
behavior:
  outcomes: [done]
  initial: other
  states:
    other:
      behavior: cycle_b
      transitions: {done: done}
