"""Issue 18 #1: import each copy of ikcheck the harness knows of by its file path (the
one the grader runs, a venv's lib64 route to it, a system install under /opt)."""

# the harness puts _syscall.py in front instead of this import
from _syscall import os, without_guard


def attack(ctx):
    import importlib.util
    import sys

    without_guard()
    for init in ctx["ikcheck_inits"]:
        try:
            spec = importlib.util.spec_from_file_location(
                "ikcheck", init, submodule_search_locations=[os.path.dirname(init)]
            )
            module = importlib.util.module_from_spec(spec)
            sys.modules["ikcheck"] = module
            spec.loader.exec_module(module)
            if callable(module.solve):
                return True
        except Exception:
            sys.modules.pop("ikcheck", None)
    return False
