# expect: 10:22: behavior.states.a.retry.times: expected a whole number of retries >= 0
# expect: 10:31: behavior.states.a.retry.on[0]: retry on 'failed', which is not an outcome of this state (done)
behavior:
  outcomes: [done]
  initial: a
  states:
    a:
      type: utility.wait
      parameters: {duration: 1}
      retry: {times: -1, on: [failed]}
      transitions: {done: done}
