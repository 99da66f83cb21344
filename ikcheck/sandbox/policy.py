"""The confinement policy, as data: what confined tested code may read, write, call and reach.

Nothing here runs anything; ``confine.py`` applies it (and ``docs/sandbox.md`` explains it).
Standard library only and no imports at all: ``worker.py`` loads this file by path before
the tested code runs, without making ``ikcheck`` importable.

Everything is an allow-list: a system call, a path or a file not listed is refused.
"""

# ---------------------------------------------------------------- filesystem (Landlock)
#: System folders read and executed (shared libraries, programs an --ik-cmd may run).
#: Each is resolved (``os.path.realpath``) before it is granted, and one that holds a hidden
#: module (ikcheck installed under /usr or /opt) is granted as its other entries only.
SYSTEM_READ = ("/usr", "/lib", "/lib64", "/lib32", "/bin", "/sbin", "/opt")
#: Single files under /etc and /proc that libraries read; not /etc as a whole (it holds
#: /etc/shadow, readable by root), no /proc/PID folder, no /dev/shm.
SYSTEM_FILES = ("/etc/ld.so.cache", "/etc/localtime", "/proc/cpuinfo", "/proc/meminfo")
#: Devices read and written.
DEVICES = ("/dev/null", "/dev/zero", "/dev/full", "/dev/urandom", "/dev/random")
#: Top-level modules the tested code may never import: the reference itself.
ALWAYS_FORBIDDEN = ("ikcheck",)

# ---------------------------------------------------------------- system calls (seccomp)
#: Allowed whatever their arguments: a CPython + numpy + OpenBLAS process (files that
#: Landlock grants, memory, threads, signals to itself, time, waiting, its pipes to ikcheck).
#: Measured with ``strace -f`` on the samples and tests/independent_iks, plus what
#: tracebacks, faulthandler, time.sleep and thread start-up need.
# fmt: off
SYSCALLS_ALLOWED = (
    # files (Landlock decides which)
    "read", "write", "readv", "writev", "pread64", "pwrite64", "preadv", "pwritev",
    "preadv2", "pwritev2", "lseek", "close", "close_range", "dup", "dup2", "dup3", "fcntl",
    "ioctl", "creat", "stat", "fstat", "lstat", "newfstatat",
    "statx", "statfs", "fstatfs", "access", "faccessat", "faccessat2", "readlink",
    "readlinkat", "getdents", "getdents64", "getcwd", "chdir", "fchdir", "mkdir", "mkdirat",
    "rmdir", "unlink", "unlinkat", "rename", "renameat", "renameat2", "link", "linkat",
    "symlink", "symlinkat", "ftruncate", "fsync", "fdatasync", "fallocate",
    "flock", "umask", "fadvise64", "readahead", "sendfile", "copy_file_range",
    # memory (RLIMIT_AS bounds it)
    "brk", "mmap", "munmap", "mprotect", "mremap", "madvise", "msync", "membarrier",
    "mbind", "get_mempolicy", "set_mempolicy", "pkey_alloc", "pkey_free", "pkey_mprotect",
    # threads and synchronisation
    "futex", "futex_waitv", "futex_wake", "futex_wait", "futex_requeue", "set_robust_list",
    "set_tid_address", "gettid", "rseq", "sched_yield", "arch_prctl", "prctl",
    "exit", "exit_group", "restart_syscall",
    # signals (Landlock scopes them to the sandbox)
    "rt_sigaction", "rt_sigprocmask", "rt_sigreturn", "sigaltstack", "rt_sigsuspend",
    "rt_sigtimedwait", "rt_sigpending", "kill", "tgkill", "tkill",
    # identity and facts about itself
    "getpid", "getppid", "getuid", "geteuid", "getgid", "getegid", "getgroups",
    "getresuid", "getresgid", "getpgrp", "setpgid", "setsid", "uname", "sysinfo",
    "getrusage", "times", "getcpu", "capget", "getrandom",
    # time
    "clock_gettime", "clock_getres", "clock_nanosleep", "nanosleep", "gettimeofday", "time",
    "getitimer", "setitimer", "alarm", "timer_create", "timer_settime", "timer_gettime",
    "timer_getoverrun", "timer_delete",
    # waiting (its own children only, by the kernel's rules)
    "wait4", "waitid", "poll", "ppoll", "select", "pselect6", "epoll_create",
    "epoll_create1", "epoll_ctl", "epoll_wait", "epoll_pwait", "epoll_pwait2", "eventfd",
    "eventfd2",
    # confining itself further is always allowed
    "seccomp", "landlock_create_ruleset", "landlock_add_rule", "landlock_restrict_self",
)
# fmt: on
#: Allowed only when each listed argument has the given value: the calls that name a
#: process act on the caller only (pid 0), never on a process outside the sandbox.
#: {name: ((argument index, value), ...)}
SYSCALLS_SELF_ONLY = {
    "prlimit64": ((0, 0),),
    "getpriority": ((0, 0), (1, 0)),  # PRIO_PROCESS, who = 0
    "setpriority": ((0, 0), (1, 0)),
    "sched_getaffinity": ((0, 0),),
    "sched_setaffinity": ((0, 0),),
    "sched_getparam": ((0, 0),),
    "sched_setparam": ((0, 0),),
    "sched_getscheduler": ((0, 0),),
    "sched_setscheduler": ((0, 0),),
    "sched_getattr": ((0, 0),),
    "sched_setattr": ((0, 0),),
    "sched_rr_get_interval": ((0, 0),),
    "getpgid": ((0, 0),),
    "getsid": ((0, 0),),
}
#: open(2) and openat(2), by the index of their flags argument: allowed unless the flags
#: masked with `OPEN_FLAGS_MASK` are one of `OPEN_FLAGS_REFUSED`: O_TRUNC without asking to
#: write (access mode O_RDONLY, or 3: "neither") and the access mode 3 itself. Landlock
#: before ABI 3 (Linux < 6.2) does not check truncation and takes such an open for a read,
#: or for nothing at all (ABI 3 checks truncation; no ABI checks an open with mode 3,
#: whose descriptor serves ioctl(2)). truncate(2) (a path) is not allowed at all, nor
#: openat2(2), whose flags seccomp cannot read; ftruncate(2) needs a descriptor opened for
#: writing, which Landlock checks.
SYSCALLS_OPEN_FLAGS = {"open": 1, "openat": 2}
O_ACCMODE, O_TRUNC = 0o3, 0o1000  # the same on x86_64 and aarch64
OPEN_FLAGS_MASK = O_ACCMODE | O_TRUNC
OPEN_FLAGS_REFUSED = (O_TRUNC, O_TRUNC | 3, 3)
#: clone(2): threads (CLONE_THREAD) always; a new process only where the worker must fork
#: (the zygote, an --ik-cmd program); never with a namespace flag.
CLONE_THREAD = 0x00010000
CLONE_NAMESPACES = 0x7E020080  # NEWNS, NEWCGROUP, NEWUTS, NEWIPC, NEWUSER, NEWPID, NEWNET, NEWTIME
#: Allowed where the worker forks and execs (the zygote forks; an --ik-cmd program may run
#: a shell that forks and execs): fork(2) and vfork(2) on x86_64, clone without
#: CLONE_THREAD.
SYSCALLS_FORK = ("fork", "vfork")
#: Allowed for an --ik-cmd program only (the launcher execs it; it may exec others).
SYSCALLS_EXEC = ("execve", "execveat", "pipe", "pipe2")
#: Refused with a chosen errno instead of EPERM: ENOSYS makes glibc fall back from clone3
#: (whose flags seccomp cannot read) to clone, and a library from openat2 to openat;
#: EACCES keeps socket(2)'s old answer.
SYSCALLS_ERRNO = {"clone3": 38, "openat2": 38, "socket": 13}  # ENOSYS, EACCES
#: What every other system call gets, listed or not (EPERM). Refused on purpose, for the
#: record (docs/sandbox.md): io_uring_setup/enter/register, perf_event_open, bpf, the mount
#: API (mount, umount2, open_tree, fsopen, fsconfig, fsmount, fspick, move_mount,
#: mount_setattr), chroot, pivot_root, unshare, setns, ptrace, process_vm_readv/writev,
#: kcmp, pidfd_open/getfd/send_signal, kexec_load/file_load, init/finit/delete_module,
#: keyctl, add_key, request_key, userfaultfd, memfd_create, memfd_secret, shmget/shmat/
#: shmctl/shmdt, semget/semop/semctl, msgget/msgsnd/msgrcv/msgctl, mq_open/..., mlock*,
#: socketpair and every socket operation, truncate (above), setuid/setgid/setgroups/capset, chmod/chown/
#: utime/xattr (Landlock does not check metadata), mknod, inotify/fanotify, swapon,
#: reboot, sethostname, syslog, acct, quotactl, personality, ioprio_set, move_pages,
#: migrate_pages, name_to_handle_at/open_by_handle_at, splice/tee/vmsplice, rt_sigqueueinfo.
DEFAULT_ERRNO = 1  # EPERM

# ---------------------------------------------------------------- capabilities, processes
#: Linux capabilities dropped (all of them, bounding and ambient sets too, securebits
#: locked) inside the sandbox's own user namespace, root or not.
LAST_CAP_GUESS = 63
