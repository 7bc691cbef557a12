# The scenario file itself asks for an endless run with a negative seed: refused before anything starts.
argv: [run, "{corpus}/team/endless.yaml", --quiet, --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/team/endless.yaml: run.duration: must be a finite number of seconds > 0, not inf'
  - '{corpus}/team/endless.yaml: run.seed: must be an integer from 0 to 18446744073709551615, not -3'
absent: ["{tmp}/out"]
