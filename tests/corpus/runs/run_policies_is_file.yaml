# A file where the policy folder goes.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out"]
setup:
  - {file: "{tmp}/out/policies"}
exit: 1
out:
  - '{tmp}/out/policies: a file is in the way of an output folder'
