# expect: 10:17: behavior.states.move.recovery: recovery state 'backup' is not a state here
behavior:
  outcomes: [done, failed]
  initial: move
  states:
    move:
      type: utility.decide
      parameters: {cases: {ok: "true"}, otherwise: failed}
      retry: {times: 2, on: [failed]}
      recovery: backup
      transitions: {ok: done}
