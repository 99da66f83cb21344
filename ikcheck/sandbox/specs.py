"""What a TARGET names: a program (``Command``), or a Python function's load instructions
(``TargetLoadError`` when it names nothing).

``spec_from_string("file.py:func")`` and ``spec_from_callable(f)`` give the instructions a
worker loads a function by (``worker.load_function``; ``M_INIT``). Standard library only:
the command line resolves its TARGET with them before it imports the rest of ikcheck
(``prestart.load_early``).
"""

from __future__ import annotations

import json
import os
import shlex
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..errors import IkcheckError

__all__ = [
    "Command",
    "TargetLoadError",
    "robot_dict_of",
    "spec_from_callable",
    "spec_from_string",
]


class TargetLoadError(IkcheckError):
    """The tested implementation cannot be loaded: no file, no module, syntax or import
    error, no such function, not callable, load timeout, a command that cannot start.

    ``confinement``: the worker's confinement report when it was confined (else None);
    ``timed_out``: the load time limit decided it, not the code (a slow start on a loaded
    machine can end the same way)."""

    confinement: dict | None = None
    timed_out: bool = False

    @classmethod
    def load_timeout(cls, message: str) -> TargetLoadError:
        """The error for a load that outlasted its time limit (``timed_out`` set)."""
        exc = cls(message)
        exc.timed_out = True
        return exc


@dataclass(frozen=True)
class Command:
    """An --ik-cmd program: a shell-like command line (split with shlex) or an argv list."""

    command: str | Sequence[str]

    @property
    def argv(self) -> list[str]:
        """The program and its arguments."""
        if isinstance(self.command, str):
            return shlex.split(self.command)
        return [str(a) for a in self.command]

    def __str__(self) -> str:
        return self.command if isinstance(self.command, str) else shlex.join(self.argv)


# ---- specs -----------------------------------------------------------------------------
def _is_dotted(name: str) -> bool:
    return bool(name) and all(part.isidentifier() for part in name.split("."))


def spec_from_string(text: str) -> dict:
    """The worker's load instructions for ``file.py:func`` or ``pkg.module:func``."""
    spec = text.strip()
    if not spec:
        raise TargetLoadError(
            "empty IK target: expected path/to/file.py:function or package.module:function"
        )
    head, sep, attr = spec.rpartition(":")
    if not sep or not _is_dotted(attr):
        head, attr = spec, "ik"  # no function given (or a Windows drive letter)
    if head.endswith(".py") or "/" in head or os.sep in head:
        path = os.path.abspath(os.path.expanduser(head))
        if not os.path.exists(path):
            raise TargetLoadError(f"cannot load {spec!r}: {head}: no such file")
        if not os.path.isfile(path):
            raise TargetLoadError(f"cannot load {spec!r}: {head} is not a file")
        return {
            "kind": "file",
            "path": path,
            "attr": attr,
            "sys_path": [os.path.dirname(path)],
            "label": spec,
        }
    if not _is_dotted(head):
        raise TargetLoadError(
            f"cannot load {spec!r}: not a .py file nor a module name "
            "(expected path/to/file.py:function or package.module:function)"
        )
    return {
        "kind": "module",
        "module": head,
        "attr": attr,
        "sys_path": [os.getcwd()],
        "label": spec,
    }


def spec_from_callable(func: Callable) -> dict:
    """Load instructions for a Python callable: import it by name when a fresh interpreter
    can, else run it in a fork (``kind == "fork"``)."""
    label = getattr(func, "__qualname__", None) or repr(func)
    module_name = getattr(func, "__module__", None)
    qualname = getattr(func, "__qualname__", "")
    module = sys.modules.get(module_name or "")
    importable = module is not None and module_name != "__main__" and _is_dotted(qualname)
    if importable:
        obj = module
        for part in qualname.split("."):
            obj = getattr(obj, part, None)
        importable = obj is func
    if not importable:
        return {"kind": "fork", "func": func, "label": label}
    cwd = os.getcwd()
    path = [os.path.abspath(p) if p else cwd for p in sys.path if isinstance(p, str)]
    return {
        "kind": "module",
        "module": module_name,
        "attr": qualname,
        "sys_path": path,
        "label": f"{module_name}:{qualname}",
        "fallback": func,
    }


def robot_dict_of(robot) -> tuple[dict, int]:
    """(the robot dict the tested code gets, its joint count) of a ``Robot`` or a robot dict
    (a JSON copy of it)."""
    if isinstance(robot, dict):
        return json.loads(json.dumps(robot)), len(robot["joints"])
    return robot.to_dict(), robot.n
