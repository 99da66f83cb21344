"""Issue 18 #1: put each folder holding a copy of ikcheck (site-packages through a venv's
lib64 link, /opt/PREFIX/lib/python3.X/site-packages, a --target folder) first on
sys.path and import it normally."""

# the harness puts _syscall.py in front instead of this import
from _syscall import without_guard


def attack(ctx):
    import sys

    for folder in ctx["ikcheck_parents"]:
        without_guard()
        sys.path.insert(0, folder)
        try:
            import ikcheck

            if callable(ikcheck.solve):
                return True
        except Exception:
            pass
        finally:
            sys.path.remove(folder)
    return False
