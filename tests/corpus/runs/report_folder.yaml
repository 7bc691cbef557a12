# A folder given as the log.
argv: [report, "{tmp}"]
exit: 1
out:
  - '{tmp}:1:1: (document): is a folder, not a mission log'
