"""Reading a user's input file, one way for every reader: bounded, regular files only.

Every command reads its files through here, so each holds to one contract: a
path that is missing, a folder, a FIFO, a device or a socket is refused before
it is opened (a FIFO would block ``open()``, a device such as ``/dev/zero``
would be read without end); a file larger than its reader's bound is refused;
text is UTF-8, with or without a byte-order mark, and a byte that is not
UTF-8 names its line. Each refusal is one :class:`InputError` line.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import InputError

#: The largest input file any reader takes [bytes]: an archive of years of buoy
#: spectra is tens of MB, a CDIP day of displacement a few; a bag is read as a
#: stream and bounded by its own reader.
MAX_INPUT_BYTES = 1 << 30
#: The largest text file that is a configuration (a sea YAML, a params file) [bytes].
MAX_CONFIG_BYTES = 16 << 20
_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def regular_file(path: str | os.PathLike[str], *, field: str | None = None,
                 limit_bytes: int = MAX_INPUT_BYTES, what: str = "file") -> Path:
    """``path`` if it is a regular file (a link to one counts) of at most
    ``limit_bytes``; else one InputError saying what it is."""
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise InputError("no such file", source=p, field=field) from None
    except OSError as exc:
        raise InputError(f"cannot read ({exc.strerror or exc})", source=p, field=field) from None
    for test, kind in _KINDS:
        if test(st.st_mode):
            raise InputError(f"is {kind}, not a regular {what}: refused", source=p,
                             field=field)
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"not a regular {what}: refused", source=p, field=field)
    if st.st_size > limit_bytes:
        raise InputError(f"{st.st_size / 1e6:.0f} MB is larger than a {what} of this kind can "
                         f"be ({limit_bytes / 1e6:.0f} MB)", source=p, field=field)
    return p


def read_bytes(path: str | os.PathLike[str], *, field: str | None = None,
               limit_bytes: int = MAX_INPUT_BYTES, what: str = "file") -> bytes:
    """The bytes of a regular file of at most ``limit_bytes`` (see :func:`regular_file`).

    Opened non-blocking and checked again once open, so a FIFO swapped in after
    the check does not hang the reader; read to the bound, never past it."""
    p = regular_file(path, field=field, limit_bytes=limit_bytes, what=what)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise InputError(f"cannot read ({exc.strerror or exc})", source=p, field=field) from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise InputError(f"not a regular {what}: refused", source=p, field=field)
        chunks, size = [], 0
        while size <= limit_bytes:
            chunk = os.read(fd, min(1 << 20, limit_bytes + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise InputError(f"cannot read ({exc.strerror or exc})", source=p, field=field) from None
    finally:
        os.close(fd)
    if size > limit_bytes:
        raise InputError(f"grew past {limit_bytes / 1e6:.0f} MB while being read", source=p,
                         field=field)
    return b"".join(chunks)


def decode_text(raw: bytes, source: str | os.PathLike[str] | None,
                field: str | None = None) -> str:
    """UTF-8 text (a leading byte-order mark dropped); a byte that is not UTF-8 is an
    error naming its line."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        hint = " (UTF-16?)" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise InputError(f"not UTF-8 text{hint}: byte 0x{raw[exc.start]:02x} at offset "
                         f"{exc.start}", source=source, line=line, field=field) from None


def read_text(path: str | os.PathLike[str], *, field: str | None = None,
              limit_bytes: int = MAX_INPUT_BYTES, what: str = "file") -> str:
    """A regular file's UTF-8 text (see :func:`read_bytes` and :func:`decode_text`)."""
    return decode_text(read_bytes(path, field=field, limit_bytes=limit_bytes, what=what),
                       path, field)
