# A sample behaviour: patrol between two waits, counting rounds, until enough rounds.
behavior:
  name: sample_patrol
  description: Wait at each end of a patrol a few times, then report.
  parameters:
    pause: {type: float, default: 0.5, description: seconds to wait at each end}
    rounds: {type: int, default: 2}
  output_keys: [count]
  userdata: {count: 0}
  outcomes: [done]
  initial: start
  states:
    start:
      type: utility.set
      parameters:
        values: {limit: $rounds}
      transitions: {done: round}
    round:
      type: statemachine
      outcomes: [finished]
      initial: there
      states:
        there:
          type: utility.wait
          parameters: {duration: $pause}
          transitions: {done: back}
        back:
          type: utility.wait
          parameters: {duration: $pause}
          transitions: {done: finished}
      transitions: {finished: count}
    count:
      type: utility.increment
      parameters: {key: count}
      transitions: {done: check}
    check:
      type: utility.decide
      parameters:
        cases: {again: "count < limit"}
        otherwise: enough
      transitions: {again: round, enough: report}
    report:
      type: utility.log
      parameters: {message: "patrolled {count} rounds", keys: [count]}
      transitions: {done: done}
