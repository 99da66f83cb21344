"""grade: a folder of submissions verified, confined, and scored (docs/grade.md)."""

#: Gradescope's visibility values (of the whole result and of each test; ``gradescope``):
#: here, so that the command line's options name them without importing the scoring.
VISIBILITIES = ("hidden", "after_due_date", "after_published", "visible")
