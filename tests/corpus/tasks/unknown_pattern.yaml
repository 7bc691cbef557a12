# expect: 5:17: task.patterns[0].pattern: unknown pattern 'check_and_delivr' (known: assembly, bound_delay, bound_reaction, check_and_deliver, check_supplies, delayed_reaction, exact_restricted_avoidance, fair_patrolling, fair_visit, future_avoidance, global_avoidance, instantaneous_reaction, lower_restricted_avoidance, ordered_patrolling, ordered_visit, past_avoidance, patrolling, prompt_reaction, sequenced_patrolling, sequenced_visit, strict_ordered_patrolling, strict_ordered_visit, upper_restricted_avoidance, visit, wait)
task:
  name: t
  patterns:
    - {pattern: check_and_delivr, station: A1}
