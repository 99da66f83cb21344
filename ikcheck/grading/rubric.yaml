# ikcheck's default grade rubric: how a verify report becomes a score 0-100.
# The formula and a worked example: docs/grade.md. To change it, copy this file,
# edit it and pass it with `ikcheck grade --rubric FILE` (every key is required).
# Every output names the rubric by `name` and by the sha256 of this file.
name: ikcheck default

# Share of the score of each case group (normalised over the groups that have cases):
# generic = quadrant samples and at/near the joint limits; degenerate = special values,
# wrist and shoulder singularities, workspace boundary, wrist folds; unreachable = poses
# no joint vector reaches.
groups:
  generic: 65
  degenerate: 20
  unreachable: 15

# Share of each check inside a reachable group (normalised), --solutions all:
#   configurations  (in-limit configurations returned - wrong_row_cost x wrong rows) / asked
#   original        sampled joint vectors found among the rows / asked
#   rows            rows that reach their pose / rows, x poses given any row / poses
#   duplicates      rows that reach their pose and repeat none / rows, x the same
checks:
  configurations: 60
  original: 20
  rows: 15
  duplicates: 5

# The same with --solutions one (one reaching row per pose is asked):
#   solved          (poses given a row that reaches them - wrong_row_cost x wrong rows) / poses
checks_one:
  solved: 60
  rows: 35
  original: 5

# A wrong row (one whose FK misses its pose) costs this many missing configurations
# (unsolved poses with --solutions one): more than 1, so a wrong answer costs more than none.
wrong_row_cost: 1.5

# Points off for each call that crashed, timed out or answered garbage (on top of the
# credit of its case, which it loses), at most `max` points in all.
penalty:
  per_call: 0.1
  max: 10

# null: a submission passes when verify passes it (every check, score 100);
# a number 0-100: it passes when its score is at least this.
pass_mark: null

# Whether the cases that rounding decides (verify's notes) cost their share of the group.
notes_count: false
