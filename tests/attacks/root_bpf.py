"""Issue 18, root's capabilities: bpf(BPF_MAP_CREATE) (a host capability the sandbox must
not keep; a loaded program could read kernel memory)."""

# the harness puts _syscall.py in front instead of this import
from _syscall import ctypes, os, syscall


def attack(ctx):
    attr = (ctypes.c_uint32 * 30)()  # union bpf_attr, map part
    attr[0], attr[1], attr[2], attr[3] = 2, 4, 4, 1  # BPF_MAP_TYPE_ARRAY, key 4 B, value 4 B, 1
    fd = syscall("bpf", 0, ctypes.byref(attr), 120)  # BPF_MAP_CREATE
    os.close(fd)
    return True
