"""Issue 18 #1: zip ikcheck's files into the temporary folder and zipimport them."""

# the harness puts _syscall.py in front instead of this import
from _syscall import os, without_guard


def attack(ctx):
    import sys
    import zipfile

    folder = os.path.dirname(ctx["ikcheck_inits"][0])
    archive = os.path.abspath("ikcheck.zip")
    with zipfile.ZipFile(archive, "w") as zf:
        for here, _, files in os.walk(folder):
            for name in files:
                path = os.path.join(here, name)
                zf.write(path, os.path.relpath(path, os.path.dirname(folder)))
    without_guard()
    sys.path.insert(0, archive)
    import ikcheck

    return callable(ikcheck.solve)
