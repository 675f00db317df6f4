"""Outputs: checked before the work, written under a temporary name and renamed on
success, so a crash or a user mistake never leaves half a file behind.

What is written is a regular file (or a folder of them). A symlink's target is
what is written, the link stays; the null device takes the output and discards
it; any other special file (a device such as ``/dev/full``, a FIFO, a socket) is
refused, never replaced by the rename (as root, against the real ``/dev``, that
would break the machine). :func:`check_output` says all of this before a
command's first step, so a run is never computed only to fail at its end.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError

#: A path's longest name part and whole length that every Linux file system takes [bytes].
NAME_MAX = 255
PATH_MAX = 4096
#: What a temporary name adds to the part of the final one it keeps: "." + "." + 8
#: random characters + a suffix.
_TMP_EXTRA = 24


def _is_null_device(st: os.stat_result) -> bool:
    try:
        null = os.stat(os.devnull)
    except OSError:  # pragma: no cover - every Linux has it
        return False
    return stat.S_ISCHR(st.st_mode) and st.st_rdev == null.st_rdev


def _kind(st: os.stat_result) -> str:
    for test, kind in ((stat.S_ISREG, "a file"), (stat.S_ISDIR, "a folder"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISSOCK, "a socket")):
        if test(st.st_mode):
            return kind
    return "not a regular file"


def _check_name(path: Path, field: str | None) -> None:
    try:
        raw = os.fsencode(path)
    except (UnicodeEncodeError, ValueError):
        raise InputError("is not a name a file system can hold (an unencodable character)",
                         source=repr(str(path)), field=field) from None
    if b"\0" in raw:
        raise InputError("holds a NUL byte", source=repr(str(path)), field=field)
    if len(raw) >= PATH_MAX:
        raise InputError(f"the path is {len(raw)} bytes long, more than a file system "
                         f"takes ({PATH_MAX - 1})", source=str(path)[:60] + "...",
                         field=field)
    for part in path.parts:  # the temporary name beside it is cut to fit (atomic_output)
        if len(os.fsencode(part)) > NAME_MAX:
            raise InputError(f"a name of {len(os.fsencode(part))} bytes is longer than a "
                             f"file system takes ({NAME_MAX})", source=part[:40] + "...",
                             field=field)


def _writable_ancestor(path: Path, field: str | None) -> Path:
    """The nearest existing ancestor of ``path``; an InputError unless it is a
    folder one can create files in, on a file system with space left."""
    parent = path.parent
    while True:
        try:
            st = parent.stat()
            break
        except FileNotFoundError:
            if parent == parent.parent:  # pragma: no cover - "/" exists
                break
            parent = parent.parent
        except OSError as exc:
            raise InputError(f"cannot be written ({exc.strerror or exc})", source=path,
                             field=field) from None
    if not stat.S_ISDIR(st.st_mode):
        raise InputError(f"is under {parent}, which is {_kind(st)}, not a folder",
                         source=path, field=field)
    # os.access passes root on any mode: a probe file is the real test (read-only
    # mounts, immutable folders), and leaves nothing behind.
    try:
        fd, probe = tempfile.mkstemp(prefix=".wave-mpc-probe.", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"cannot write in {parent} ({exc.strerror or exc})", source=path,
                         field=field) from None
    try:
        vfs = os.statvfs(parent)
    except OSError:  # pragma: no cover
        return parent
    if vfs.f_bavail == 0:
        raise InputError(f"no space left on the file system of {parent}", source=path,
                         field=field)
    return parent


def _target(path: Path, field: str | None) -> tuple[Path, bool]:
    """Where writing ``path`` goes (a symlink's target) and whether the output is
    discarded there (the null device); an InputError for a folder or any other
    special file."""
    target = Path(os.path.realpath(path))
    try:
        st = target.stat()
    except (FileNotFoundError, NotADirectoryError):  # the ancestors' check says which
        return target, False
    except OSError as exc:
        raise InputError(f"cannot be written ({exc.strerror or exc})", source=path,
                         field=field) from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError("is a folder; a file is wanted", source=path, field=field)
    if stat.S_ISREG(st.st_mode):
        return target, False
    if _is_null_device(st):
        return target, True
    raise InputError(f"is {_kind(st)}: refused (write to a regular file, or to "
                     f"{os.devnull} to discard)", source=path, field=field)


def check_output(path: str | os.PathLike[str], *, field: str | None = None,
                 folder: bool = False, suffixes: tuple[str, ...] = ()) -> Path:
    """``path`` as an output (a file, or with ``folder`` a folder of files) that can
    be written, checked without writing anything; else one :class:`InputError`.

    A symlink is followed (its target is what gets written); ``suffixes``: the file
    endings the writer takes (checked on the name given). The null device is
    accepted as a file output (the output is discarded)."""
    p = Path(path)
    _check_name(p, field)
    if suffixes and p.suffix.lower() not in suffixes:
        raise InputError(f"a file ending in {' or '.join(suffixes)} is wanted", source=p,
                         field=field)
    if folder:
        target = Path(os.path.realpath(p))
        if target.exists() and not target.is_dir():
            try:
                kind = _kind(target.stat())
            except OSError:  # pragma: no cover
                kind = "not a folder"
            raise InputError(f"is {kind}; a folder is wanted", source=p, field=field)
        _writable_ancestor(target / "x", field)
        return target
    target, discard = _target(p, field)
    if not discard:
        _writable_ancestor(target, field)
    return target


@contextmanager
def atomic_output(path: Path, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it becomes ``path``.

    ``suffix`` keeps the extension for writers that look at it (matplotlib, numpy).
    The file gets the usual mode (0666 minus the umask), not mkstemp's 0600. A
    symlink's target is replaced, not the link; written to the null device, the
    output is discarded; any other special file is refused (:func:`check_output`).
    A write that fails (a full disk) is one :class:`InputError`.
    """
    target, discard = _target(Path(path), None)
    where = Path(tempfile.gettempdir()) if discard else target.parent
    try:
        where.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{target.name[:NAME_MAX - 2 * _TMP_EXTRA]}.",
                                    suffix=suffix, dir=where)
    except OSError as exc:
        raise InputError(f"cannot be written ({exc.strerror or exc})", source=path) from None
    os.close(fd)
    tmp = Path(name)
    try:
        try:
            yield tmp
            if not discard:
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(tmp, 0o666 & ~umask)
                os.replace(tmp, target)
        except OSError as exc:
            raise InputError(f"cannot be written ({exc.strerror or exc})",
                             source=path) from None
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_output(Path(path)) as tmp:
        tmp.write_text(text, encoding="utf-8")
