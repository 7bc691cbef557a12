"""The runtime execution monitor: a page in the browser that shows a running team (or a
saved mission log) and takes the operator's commands, as FlexBE's operator station does.

It is a view of the event stream (DESIGN.md section 8): it reads events, behaviour
structures and the map through the layers' public API, and commands go back through
the policy executor's and behaviour runner's operator API.
"""
