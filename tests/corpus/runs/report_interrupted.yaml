# A run stopped with Ctrl-C: it wrote its verdict of what happened, marked interrupted.
argv: [report, "{corpus}/logs/interrupted.jsonl", --out, "{tmp}/out"]
exit: 3
out:
  - '{corpus}/logs/interrupted.jsonl: interrupted at 0:21 of the planned 0:40 by SIGINT'
  - '{tmp}/out/report.md'
  - '{tmp}/out/timeline.png'
