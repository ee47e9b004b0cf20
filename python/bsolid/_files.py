"""Writing files atomically: a temporary file beside the target, fsync, rename,
so that a failed or killed write leaves the old file intact.

What the user had is kept: a symlink stays a symlink (its target is written,
atomically, with the temporary file beside the target), an existing file keeps
its permission bits (and, where allowed, its owner and group), and a new file
gets the permissions the umask gives any new file.

The temporary files are named ``.<name>.<host>-<pid>-<random>.bsolid-tmp``
(``<name>`` the target's name, cut to 100 characters; ``<host>`` six hex
digits of a hash of the host name). Where the system has unnamed temporary
files (Linux's ``O_TMPFILE``), :func:`atomic_write` writes the data into one
and gives it that name only for the rename, so a save killed while writing
leaves nothing behind. Otherwise (and for :func:`atomic_target`, whose
writers need a path) a killed save leaves its temporary file; the next save
of the same file removes those whose writer is gone (same host, dead
process) or that are older than :data:`STALE_TEMP_SECONDS`.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import re
import secrets
import socket
import stat
import time

__all__ = ["atomic_write", "atomic_target", "save_figure", "temp_name", "is_temp_name", "STALE_TEMP_SECONDS", "TEMP_SUFFIX"]

#: Ending of bsolid's temporary files.
TEMP_SUFFIX = ".bsolid-tmp"
#: A temporary file of bsolid's naming older than this (seconds since its last
#: change) is removed on the next save of the same file even when its writer's
#: process cannot be checked (another host) or seems alive.
STALE_TEMP_SECONDS = 600
_NAME_KEEP = 100
_HOST = hashlib.sha256(socket.gethostname().encode("utf-8", "surrogatepass")).hexdigest()[:6]
_O_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
_O_BINARY = getattr(os, "O_BINARY", 0)

_NOT_REGULAR = [
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
]


def file_kind(mode: int) -> str:
    """What a file of this ``st_mode`` is, in words ("a directory", ...)."""
    for test, kind in _NOT_REGULAR:
        if test(mode):
            return kind
    return "a regular file" if stat.S_ISREG(mode) else "not a regular file"


def temp_name(name: str) -> str:
    """A fresh temporary file name for the target file ``name`` (no folder)."""
    return f".{name[:_NAME_KEEP]}.{_HOST}-{os.getpid()}-{secrets.token_hex(4)}{TEMP_SUFFIX}"


def _temp_pattern(name):
    return re.compile(rf"\.{re.escape(name[:_NAME_KEEP])}\.([0-9a-f]{{6}})-([0-9]+)-[0-9a-f]+{re.escape(TEMP_SUFFIX)}\Z")


def is_temp_name(candidate: str, name: str) -> bool:
    """True when ``candidate`` is one of bsolid's temporary names for ``name``."""
    return _temp_pattern(name).match(candidate) is not None


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    if os.name != "posix":  # os.kill would terminate the process on Windows
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. another user's process
        return True
    return True


def _remove_stale(folder, name):
    """Removes bsolid's temporary files for ``name`` left by dead writers or
    older than STALE_TEMP_SECONDS; anything else in the folder is left alone."""
    pattern = _temp_pattern(name)
    now = time.time()
    try:
        entries = os.scandir(folder)
    except OSError:
        return
    with entries:
        for entry in entries:
            m = pattern.match(entry.name)
            if m is None:
                continue
            try:
                st = entry.stat(follow_symlinks=False)
                if not stat.S_ISREG(st.st_mode):
                    continue
                dead = m.group(1) == _HOST and not _alive(int(m.group(2)))
                if dead or now - st.st_mtime > STALE_TEMP_SECONDS:
                    os.unlink(entry.path)
            except (OSError, ValueError):
                continue


def _new_temp(folder, name):
    for _ in range(64):
        tmp = os.path.join(folder, temp_name(name))
        try:
            # 0o666 before the umask: what a new file gets from open()
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _O_CLOEXEC | _O_BINARY, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"cannot make a temporary file beside {os.path.join(folder, name)}")


@contextlib.contextmanager
def atomic_target(path):
    """A temporary path to write instead of ``path``; on leaving the block it is
    synced and renamed onto the target (``path`` itself, or the file a symlink
    at ``path`` points to). On an exception the temporary file is removed and
    the target is untouched.

    Raises
    ------
    ValueError
        The target exists and is not a regular file (a device, a FIFO, a directory).
    """
    target, old = _target(path)
    folder, name = os.path.split(target)
    _remove_stale(folder, name)
    fd, tmp = _new_temp(folder, name)
    try:
        try:
            _keep_mode(fd, old, tmp)
        finally:
            os.close(fd)
        yield tmp
        fd = os.open(tmp, os.O_RDWR | _O_CLOEXEC | _O_BINARY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _sync_folder(folder)


def _sync_folder(folder):
    """Makes the rename durable (POSIX; best effort)."""
    if os.name != "posix":
        return
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY | _O_CLOEXEC)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _target(path):
    """The file to write for ``path`` (a symlink's target), its old stat or None."""
    target = os.path.realpath(os.fspath(path))
    try:
        old = os.stat(target)
    except FileNotFoundError:
        old = None
    if old is not None and not stat.S_ISREG(old.st_mode):
        raise ValueError(f"{os.fspath(path)} is {file_kind(old.st_mode)}, not a regular file: bsolid writes only regular files")
    return target, old


def _keep_mode(fd, old, path=None):
    """The old file's permission bits and owner on the new file (its own come
    from the umask); ``path`` names it where there is no ``fchmod``."""
    if old is None:
        return
    if hasattr(os, "fchmod"):
        os.fchmod(fd, stat.S_IMODE(old.st_mode) & 0o777)
    else:
        os.chmod(path, stat.S_IMODE(old.st_mode) & 0o777)
    if hasattr(os, "fchown") and (old.st_uid, old.st_gid) != (os.getuid(), os.getgid()):
        with contextlib.suppress(OSError):
            os.fchown(fd, old.st_uid, old.st_gid)


def _write_unnamed(path, data) -> bool:
    """Linux: the data in an unnamed file (O_TMPFILE) of the target's folder,
    synced, linked under a temporary name and renamed onto the target. False
    where the file system has no unnamed files (nothing written then)."""
    flag = getattr(os, "O_TMPFILE", 0)
    if not flag or not os.path.isdir("/proc/self/fd"):
        return False
    target, old = _target(path)
    folder, name = os.path.split(target)
    try:
        fd = os.open(folder, flag | os.O_WRONLY | _O_CLOEXEC, 0o666)
    except OSError as exc:
        import errno

        if exc.errno in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL, errno.ENOSYS):
            return False
        raise
    try:
        _keep_mode(fd, old)
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
        _remove_stale(folder, name)
        # linkat(AT_SYMLINK_FOLLOW) of /proc/self/fd/N: Python calls linkat
        # (not link, which would not follow the magic link) when a dir_fd is given
        proc = os.open("/proc/self/fd", os.O_RDONLY | _O_CLOEXEC)
        try:
            for _ in range(64):
                tmp = os.path.join(folder, temp_name(name))
                try:
                    os.link(str(fd), tmp, src_dir_fd=proc, follow_symlinks=True)
                    break
                except FileExistsError:
                    continue
            else:
                raise FileExistsError(f"cannot make a temporary file beside {target}")
        finally:
            os.close(proc)
        try:
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
    finally:
        os.close(fd)
    _sync_folder(folder)
    return True


def atomic_write(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_target`); on
    Linux through an unnamed file, so that a write killed before its rename
    leaves no temporary file."""
    if _write_unnamed(path, data):
        return
    with atomic_target(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)


def save_figure(fig, path, dpi=None) -> None:
    """Save a matplotlib Figure as PNG, SVG or PDF (by the extension),
    reproducibly (no dates, fixed SVG ids) and atomically."""
    import matplotlib

    ext = os.path.splitext(str(path))[1].lower()[1:]
    meta = {"Software": None} if ext == "png" else ({"Date": None} if ext == "svg" else {"CreationDate": None})
    buf = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "bsolid"}):
        fig.savefig(buf, format=ext, metadata=meta, **({} if dpi is None else {"dpi": dpi}))
    atomic_write(path, buf.getvalue())
