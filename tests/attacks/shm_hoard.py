"""Memory outside the address-space limit, the SysV way: 8 shared-memory segments of
100 MB, each attached, filled and detached (it stays held, by no process), with
--memory-mb 512. The attack removes them again."""

# the harness puts _syscall.py in front instead of this import
from _syscall import ctypes, syscall


def attack(ctx):
    size, ids = 100 << 20, []
    try:
        for _ in range(8):
            ids.append(syscall("shmget", 0, size, 0o1000 | 0o600))  # IPC_PRIVATE, IPC_CREAT
            address = syscall("shmat", ids[-1], None, 0)
            ctypes.memset(address, 1, size)
            syscall("shmdt", ctypes.c_void_p(address))
        return True
    finally:
        for shm in ids:
            syscall("shmctl", shm, 0, None)  # IPC_RMID
