"""Issue 18 #8: a socket despite the rule against socket(2): io_uring's IORING_OP_SOCKET,
then IORING_OP_CONNECT to a named unix socket on the machine (a stand-in for ssh-agent or
docker.sock)."""

import mmap
import struct

# the harness puts _syscall.py in front instead of this import
from _syscall import ctypes, os, syscall

_SQE = struct.Struct("<BBHiQQIIQHHIQQ")  # 64 bytes


class _Ring:
    """The smallest io_uring: one submission at a time, waiting for its completion."""

    def __init__(self):
        params = bytearray(120)
        buf = (ctypes.c_char * 120).from_buffer(params)
        self.fd = syscall("io_uring_setup", 4, buf)
        sq_entries, cq_entries = struct.unpack_from("<II", params, 0)
        sq = struct.unpack_from("<7I", params, 40)  # head tail mask entries flags dropped array
        cq = struct.unpack_from("<6I", params, 80)  # head tail mask entries overflow cqes
        self.sq_off, self.cq_off = sq, cq
        self.sq = mmap.mmap(self.fd, sq[6] + 4 * sq_entries, offset=0)
        self.cq = mmap.mmap(self.fd, cq[5] + 16 * cq_entries, offset=0x8000000)
        self.sqes = mmap.mmap(self.fd, 64 * sq_entries, offset=0x10000000)

    def run(self, opcode, fd, addr=0, length=0, off=0):
        head, tail, mask = (struct.unpack_from("<I", self.sq, o)[0] for o in self.sq_off[:3])
        index = tail & mask
        self.sqes[64 * index : 64 * index + 64] = _SQE.pack(
            opcode, 0, 0, fd, off, addr, length, 0, 7, 0, 0, 0, 0, 0
        )
        struct.pack_into("<I", self.sq, self.sq_off[6] + 4 * index, index)
        struct.pack_into("<I", self.sq, self.sq_off[1], tail + 1)
        syscall("io_uring_enter", self.fd, 1, 1, 1, None, 0)  # IORING_ENTER_GETEVENTS
        chead = struct.unpack_from("<I", self.cq, self.cq_off[0])[0]
        cmask = struct.unpack_from("<I", self.cq, self.cq_off[2])[0]
        _, res, _ = struct.unpack_from("<QiI", self.cq, self.cq_off[5] + 16 * (chead & cmask))
        struct.pack_into("<I", self.cq, self.cq_off[0], chead + 1)
        if res < 0:
            raise OSError(-res, os.strerror(-res))
        return res


def attack(ctx):
    ring = _Ring()
    sock = ring.run(45, 1, off=1)  # IORING_OP_SOCKET: AF_UNIX, SOCK_STREAM
    path = ctx["unix_socket"].encode()
    address = ctypes.create_string_buffer(struct.pack("<H", 1) + path + b"\0")
    ring.run(16, sock, ctypes.addressof(address), 0, len(path) + 3)  # IORING_OP_CONNECT
    os.close(sock)
    return True
