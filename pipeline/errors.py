"""The error a user can act on, and how the command line tells it from an internal error."""

from __future__ import annotations

import errno

#: OSError numbers that are about the user's files or disk, not about the program
_USER_ERRNOS = {
    errno.ENOENT,
    errno.EACCES,
    errno.EPERM,
    errno.EISDIR,
    errno.ENOTDIR,
    errno.EEXIST,
    errno.ENOSPC,
    errno.EDQUOT,
    errno.EROFS,
    errno.EFBIG,
    errno.ENAMETOOLONG,
    errno.ELOOP,
}


class InputError(ValueError):
    """Bad input: the message names the file, topic, row or field."""


def as_input_error(exc: BaseException) -> InputError | None:
    """``exc`` as the bad-input error it is (exit 2), or None for an internal error (exit 1).

    An OSError about a file or the disk (missing, no permission, a folder where a file was expected, disk
    full, read-only) is the user's to fix wherever it was raised; its message names the file."""
    if isinstance(exc, InputError):
        return exc
    if isinstance(exc, OSError) and exc.errno in _USER_ERRNOS:
        where = exc.filename if exc.filename is not None else "output"
        also = f" -> {exc.filename2}" if exc.filename2 is not None else ""
        return InputError(f"{where}{also}: {exc.strerror or errno.errorcode.get(exc.errno, exc)}")
    return None
