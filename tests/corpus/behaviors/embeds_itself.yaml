# expect: 7:17: behavior.states.again.behavior: behaviour embeds itself: embeds_itself -> embeds_itself
behavior:
  outcomes: [done]
  initial: again
  states:
    again:
      behavior: embeds_itself
      transitions: {done: done}
