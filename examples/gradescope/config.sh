# What the autograder checks: edit this file, then zip the folder's files (not the folder).
# Sourced by run_autograder (bash).

# The robot: a bundled name (ikcheck robots) or a robot file put next to this file.
ROBOT="puma560"
# The file students submit and the function in it: f(T) or f(T, robot).
ENTRY="ik.py"
FUNCTION="ik"
# The assignment's points on Gradescope (the 0-100 score is scaled to them).
POINTS=100
# When students see the results: visible, hidden, after_due_date or after_published.
VISIBILITY="visible"
# A rubric file next to this file (copy the default: ikcheck grade --show-rubric), or "".
RUBRIC=""
# Further verify options, e.g. "--samples 20 --solutions one".
OPTIONS=""
