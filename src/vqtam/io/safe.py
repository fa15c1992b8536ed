"""The one place where vqtam decides what it may write, read and quote.

Every writer and every reader of a user's file goes through these helpers, so that one rule
holds everywhere:

- **Writes reach only what the user named.** :func:`create_exclusive` makes a new file with
  ``O_CREAT | O_EXCL | O_NOFOLLOW``: a symbolic link, a FIFO or any file already at the path
  is never followed, truncated or waited on. :func:`member_path` checks a file name read from
  a file (a report's manifest) against its folder: ``..``, an absolute path or a link that
  leads out is refused, so nothing outside the folder is ever deleted.
  (:func:`vqtam.io.atomic_open` is the writer of whole files: temporary file + rename.)
- **Reads are of regular files, and bounded.** :func:`read_regular` opens with
  ``O_NONBLOCK`` (a FIFO never blocks the open), checks with ``fstat`` that the open file is
  regular and reads at most ``max_bytes``: ``/dev/zero`` and a FIFO are refused at once.
- **Echoed input is cut.** :func:`shorten` makes one readable line of any value a message
  quotes (a 20 MB comment line, a deeply nested JSON value).
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

__all__ = [
    "MAX_ECHO",
    "create_exclusive",
    "member_path",
    "open_existing",
    "open_regular",
    "read_regular",
    "read_text",
    "shorten",
    "shorten_line",
]

#: Most characters of user input quoted in a message.
MAX_ECHO = 80

_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISLNK, "a symbolic link"),
)


def kind_of(mode: int) -> str:
    """``"a FIFO (named pipe)"``, ``"a folder"``, ... for a ``st_mode``."""
    return next((what for test, what in _KINDS if test(mode)), "not a regular file")


def shorten(value, limit: int = MAX_ECHO) -> str:
    """One line of at most about ``limit`` characters showing ``value`` (its ``repr`` unless
    a ``str``); a longer text keeps its start and says how long it was.

    >>> shorten("x" * 1000, 20)
    'xxxxxxxxxxxxxxxxxxxx... (1,000 characters)'
    """
    text = value if isinstance(value, str) else _safe_repr(value)
    one = " ".join(text[: 4 * limit + 64].split())
    if len(text) <= limit:
        return one
    return f"{one[:limit]}... ({len(text):,} characters)"


#: Longest error line printed, and longest run without whitespace kept whole in it (user
#: input quoted in a line is cut first, word by word; a file's path stays whole up to
#: :data:`MAX_PATH_ECHO`).
MAX_LINE, MAX_WORD, MAX_PATH_ECHO = 1000, 240, 1024


def shorten_line(text: str, limit: int = MAX_LINE) -> str:
    """One line of at most about ``limit`` characters.

    Every whitespace-free run longer than :data:`MAX_WORD` (:data:`MAX_PATH_ECHO` for a path,
    a run with a ``/``) is cut by :func:`shorten`; then the middle of a line still too long
    gives way, so its start (what failed) and its end (what to do) stay readable.
    """
    text = str(text)
    words = text[: 64 * limit].split()
    if len(text) > 64 * limit:
        words.append(f"... ({len(text):,} characters)")
    line = " ".join(
        shorten(w, MAX_WORD) if len(w) > (MAX_PATH_ECHO if "/" in w else MAX_WORD) else w
        for w in words
    )
    if len(line) <= limit:
        return line
    head, tail = (2 * limit) // 3, limit // 3
    return f"{line[:head]} ... {line[-tail:]}"


def _safe_repr(value) -> str:
    try:
        return repr(value)
    except (RecursionError, ValueError):  # a deeply nested value, a huge int
        return f"<{type(value).__name__} too deep or large to show>"


def create_exclusive(path, what: str = "file", mode: int = 0o666) -> int:
    """Create ``path`` as a new regular file and return its descriptor (write only).

    ``O_CREAT | O_EXCL | O_NOFOLLOW``: whatever is already at ``path`` (a file, a symbolic
    link, even a dangling one, a FIFO) makes it fail with :class:`FileExistsError`; nothing
    is followed, truncated or waited on. The mode is ``mode`` less the umask.
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
    try:
        return os.open(path, flags, mode)
    except FileExistsError:
        raise FileExistsError(errno.EEXIST, f"{what} {path} already exists", str(path)) from None


def open_existing(path, what: str = "file") -> int:
    """Open an existing ``path`` read-only without following a link or waiting on a FIFO;
    refuse (ValueError) anything but a regular file. Returns the descriptor."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ValueError(
                f"{what} {path} is a symbolic link; refusing to follow it (remove it)"
            ) from None
        raise
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise ValueError(
            f"{what} {path} is {kind_of(st.st_mode)}, not a regular file; refusing to use it "
            "(remove it)"
        )
    return fd


def open_regular(path, what: str = "file") -> int:
    """Open the regular file ``path`` read-only (a link to one is followed) without ever
    blocking: ``O_NONBLOCK``, then ``fstat`` of the open file. Returns the descriptor.

    Raises FileNotFoundError, or ValueError naming the file (a FIFO, a device, a folder).
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} {path}: No such file or directory") from None
    except OSError as exc:
        raise ValueError(f"{what} {path}: cannot be read ({exc.strerror})") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise ValueError(f"{what} {path} is {kind_of(st.st_mode)}, not a regular file")
    return fd


def read_regular(path, max_bytes: int, what: str = "file") -> bytes:
    """The bytes of the regular file ``path`` (:func:`open_regular`), at most ``max_bytes``.

    The size is checked before reading and again while reading (a file that grows).
    Raises FileNotFoundError, or ValueError naming the file.
    """
    path = Path(path)
    fd = open_regular(path, what)
    with os.fdopen(fd, "rb") as fh:
        size = os.fstat(fd).st_size
        too_big = ValueError(
            f"{what} {path}: {max(size, max_bytes + 1):,} bytes or more; at most "
            f"{max_bytes:,} are read (give a smaller file)"
        )
        if size > max_bytes:
            raise too_big
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise too_big
    return data


def read_text(path, max_bytes: int, what: str = "file") -> str:
    """:func:`read_regular` decoded as UTF-8; a file in another encoding is refused naming
    the file, the byte offset and the encoding expected."""
    data = read_regular(path, max_bytes, what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        hint = (
            " (it looks like UTF-16: save it as UTF-8)"
            if data[:2] in (b"\xff\xfe", b"\xfe\xff")
            else ""
        )
        raise ValueError(
            f"{what} {path} is not UTF-8 text: byte {exc.start} is {data[exc.start]:#04x}{hint}"
        ) from None


def member_path(folder, rel) -> Path | None:
    """``folder / rel`` if ``rel`` names a file inside ``folder``, else None.

    ``rel`` comes from a file (a manifest) and is not trusted: it must be a relative path of
    plain parts (no ``..``, no ``.``, no empty part, no NUL), and no part on the way may be a
    symbolic link, so the result stays inside ``folder`` however the folder was changed.
    """
    if not isinstance(rel, str) or not rel or "\x00" in rel or rel.startswith(("/", "\\")):
        return None
    parts = rel.split("/")
    if any(p in ("", ".", "..") or "\\" in p for p in parts):
        return None
    base = Path(folder)
    p = base
    for part in parts:
        p = p / part
        if p.is_symlink():
            return None
    return p
