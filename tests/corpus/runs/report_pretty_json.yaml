# A JSON document that is not JSON lines.
argv: [report, "{corpus}/logs/pretty.json", --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/logs/pretty.json:1:2: (line): not JSON: Expecting property name enclosed in double quotes'
  - '{corpus}/logs/pretty.json:2:11: (line): not JSON: Extra data'
  - '{corpus}/logs/pretty.json:3:9: (line): not JSON: Extra data'
  - '{corpus}/logs/pretty.json:4:1: (line): not an event: a JSON text, expected an object'
  - '{corpus}/logs/pretty.json:5:3: (line): not JSON: Expecting value'
  - '{corpus}/logs/pretty.json:6:13: (line): not JSON: Extra data'
  - '{corpus}/logs/pretty.json:7:1: (line): not JSON: Expecting value'
