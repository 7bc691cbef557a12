# --seed 18446744073709551616.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out", --seed, "18446744073709551616"]
exit: 1
out: []
err:
  - 'skillweave run: argument --seed: must be an integer from 0 to 18446744073709551615, not 18446744073709551616'
