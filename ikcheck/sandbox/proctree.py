"""Process trees on Linux (via /proc): find, freeze and kill every descendant of a process.

Used by the target worker (a timeout or the end of a run kills what the tested code
started) and by grade (a submission over its total time loses its whole tree). Both
roots are child subreapers (``worker.become_subreaper``), so processes detached with
setsid() or a double fork are still their descendants. Where there is no /proc the
tree is empty and only the root and its process group are killed.

A pid that the tested code's side reports (the zygote's "forked" frame, which the tested
code can forge) is never signalled as such: `CallProcess.check` accepts it only when it
names a live descendant of the worker in the worker's session, and holds it by a pidfd,
so a pid reused by another process is never hit; its process group is killed member by
member, each checked to be in that session (`CallProcess.kill_group`).
"""

from __future__ import annotations

import os
import signal

#: Passes over /proc when freezing a tree: each stops the descendants found so far, so a
#: process forking meanwhile is caught in the next pass.
FREEZE_ROUNDS = 4


def _read_small(path: str) -> bytes:
    """The bytes of the small file ``path`` (a /proc entry), by plain ``os`` calls: a
    tree scan reads every process's stat, several times a run, and ``open()``'s file
    objects cost three times as much. Raises OSError."""
    fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    try:
        parts = [os.read(fd, 4096)]
        while len(parts[-1]) == 4096:
            parts.append(os.read(fd, 4096))
    finally:
        os.close(fd)
    return b"".join(parts)


def proc_stat(pid: int) -> tuple[int, int, int] | None:
    """(ppid, process group, session) of ``pid`` from /proc, None when gone or unreadable."""
    try:
        stat = _read_small(f"/proc/{int(pid)}/stat")
    except (OSError, ValueError):
        return None
    # "pid (comm) state ppid pgrp session ...": comm may hold spaces and parentheses.
    fields = stat.rsplit(b")", 1)[-1].split()
    try:
        return int(fields[1]), int(fields[2]), int(fields[3])
    except (IndexError, ValueError):
        return None


def all_stats() -> dict[int, tuple[int, int, int]]:
    """pid -> (ppid, process group, session) of every process (from /proc); {} without."""
    try:
        names = os.listdir("/proc")
    except OSError:
        return {}
    stats = {}
    for name in names:
        if name.isdigit():
            stat = proc_stat(int(name))
            if stat is not None:
                stats[int(name)] = stat
    return stats


def children_map(stats: dict[int, tuple[int, int, int]] | None = None) -> dict[int, list[int]]:
    """Parent pid -> child pids of every process (from /proc, or ``stats`` of `all_stats`)."""
    tree: dict[int, list[int]] = {}
    for pid, (ppid, _, _) in (all_stats() if stats is None else stats).items():
        tree.setdefault(ppid, []).append(pid)
    return tree


def descendants(pid: int, stats: dict[int, tuple[int, int, int]] | None = None) -> list[int]:
    """Every live descendant of ``pid``, nearest first (from ``stats`` when given)."""
    children = children_map(stats)
    out, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(0), ()):
            out.append(child)
            todo.append(child)
    return out


def freeze_tree(root: int) -> set[int]:
    """SIGSTOP every descendant of ``root`` (not ``root``) and return their pids.

    Stopped, they cannot fork again before they are killed. Repeats until a pass finds
    no new descendant (at most FREEZE_ROUNDS passes).
    """
    found: set[int] = set()
    for _ in range(FREEZE_ROUNDS):
        new = set(descendants(root)) - found
        if not new:
            break
        signal_all(new, signal.SIGSTOP)
        found |= new
    return found


def signal_all(pids, sig) -> None:
    """Send ``sig`` to each pid, ignoring processes already gone."""
    for p in pids:
        try:
            os.kill(p, sig)
        except OSError:
            pass


def kill_tree(pid: int, *, include_root: bool = True) -> None:
    """SIGKILL every descendant of ``pid`` (frozen first), and ``pid`` and its process group."""
    if include_root:
        signal_all([pid], signal.SIGSTOP)
    tree = freeze_tree(pid)
    signal_all(([pid] if include_root else []) + sorted(tree), signal.SIGKILL)
    if include_root:
        try:
            os.killpg(pid, signal.SIGKILL)
        except OSError:
            pass


def _ns_pids(pid: int) -> list[int]:
    """``pid`` as each pid namespace it is in numbers it (/proc NSpid), outermost first."""
    try:
        with open(f"/proc/{pid}/status", "rb") as f:
            for line in f:
                if line.startswith(b"NSpid:"):
                    return [int(x) for x in line.split()[1:]]
    except (OSError, ValueError):
        pass
    return [pid]


def _open_pidfd(pid: int) -> int:
    """A pidfd of ``pid`` (Linux >= 5.3), -1 where there is none or ``pid`` is gone."""
    try:
        return os.pidfd_open(pid)
    except (AttributeError, OSError):
        return -1


def _pidfd_signal(pidfd: int, sig: int) -> bool:
    """Send ``sig`` through ``pidfd``; False when its process is gone (or it cannot)."""
    try:
        signal.pidfd_send_signal(pidfd, sig)
        return True
    except (AttributeError, OSError):
        return False


class CallProcess:
    """A process whose pid came from the untrusted side, checked to belong to the sandbox.

    ``pid`` (in ikcheck's numbering), ``session`` (the worker's session it was found in),
    ``root`` (the worker it descends from) and ``pidfd`` (-1 where Linux has none). Build
    it with `check`; signal it only through `kill` and `kill_group`.
    """

    def __init__(self, pid: int, session: int, root: int, pidfd: int) -> None:
        self.pid, self.session, self.root, self.pidfd = pid, session, root, pidfd

    @classmethod
    def check(cls, root: int, reported: int, *, scan: bool = True) -> CallProcess | None:
        """The live descendant of ``root`` in ``root``'s session that ``reported`` names
        (its pid, or, with ``scan``, its pid in a pid namespace of the sandbox), or None.

        The pidfd is opened before the check and proven alive after it, so the checked
        process and the one held are the same even if pids are reused meanwhile.
        """
        root_stat = proc_stat(root)
        if root_stat is None or reported <= 1:
            return None
        session = root_stat[2]
        for pid in cls._candidates(root, reported, scan):
            pidfd = _open_pidfd(pid)
            stat = proc_stat(pid)
            ours = stat is not None and stat[2] == session and is_descendant(root, pid)
            if ours and (pidfd < 0 or _pidfd_signal(pidfd, 0)):
                return cls(pid, session, root, pidfd)
            if pidfd >= 0:
                os.close(pidfd)
        return None

    @staticmethod
    def _candidates(root: int, reported: int, scan: bool) -> list[int]:
        """Pids that ``reported`` may be: itself (one pid namespace, the usual case), else
        (``scan``) any descendant of ``root`` that a pid namespace numbers ``reported``."""
        stat = proc_stat(reported)
        if stat is not None and stat[0] == root:
            return [reported]
        if not scan:
            return []
        return [pid for pid in descendants(root) if reported in _ns_pids(pid)]

    def kill(self) -> None:
        """SIGKILL the process itself (never another one that reused its pid)."""
        if self.pidfd >= 0:
            _pidfd_signal(self.pidfd, signal.SIGKILL)
        elif (stat := proc_stat(self.pid)) is not None and stat[2] == self.session:
            signal_all([self.pid], signal.SIGKILL)

    def kill_group(self) -> None:
        """SIGKILL every process of its process group that is in its session (what it
        left behind), whether it still lives or not; each member is checked first."""
        try:
            os.killpg(self.pid, 0)  # signal 0 does nothing: is there such a group at all?
        except OSError:
            return
        members = [
            pid
            for pid, (_, pgrp, session) in all_stats().items()
            if pgrp == self.pid and session == self.session
        ]
        signal_all(members, signal.SIGKILL)

    def close(self) -> None:
        """Release the pidfd."""
        if self.pidfd >= 0:
            os.close(self.pidfd)
            self.pidfd = -1


def is_descendant(root: int, pid: int) -> bool:
    """Whether ``pid``'s chain of parents in /proc reaches ``root``."""
    current = pid
    for _ in range(4096):  # a chain longer than that is no tree of ours
        stat = proc_stat(current)
        if stat is None or current <= 1:
            return False
        if stat[0] == root:
            return True
        current = stat[0]
    return False
