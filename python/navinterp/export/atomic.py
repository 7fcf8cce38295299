"""Files written whole or not at all: each output goes to a temporary file beside its target and is
renamed onto it when complete (`os.replace`, atomic on one file system). An interrupted write leaves
the target as it was (or absent) and at most a hidden temporary file, `.NAME.XXXX.navinterp-tmp.SUFFIX`.

Every OS error a user can cause (a missing folder, a file where a folder should be, a folder or a
device where a file should be, no permission, a full disk) is a `NavinterpError` naming the file.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..errors import NavinterpError

TEMP_TAG = ".navinterp-tmp"


def is_temporary(name: str) -> bool:
    """Whether `name` is one of the temporary files `atomic_write` makes."""
    return name.startswith(".") and TEMP_TAG in name


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_output_file(target: Path) -> None:
    """Refuse a target that cannot be an ordinary output file, before any work is done."""
    parent = target.parent
    if target.exists() or target.is_symlink():
        try:
            mode = os.stat(target).st_mode
        except OSError as e:
            raise NavinterpError(f"{target}: cannot write: {e.strerror}") from None
        if stat.S_ISDIR(mode):
            raise NavinterpError(f"{target}: is a folder; give a file name")
        if not stat.S_ISREG(mode):
            raise NavinterpError(f"{target}: is not a regular file (a device or pipe); give a file name")
    if not parent.exists():
        raise NavinterpError(f"{target}: the folder {parent} does not exist")
    if not parent.is_dir():
        raise NavinterpError(f"{target}: {parent} is not a folder")


@contextlib.contextmanager
def atomic_write(target: str | Path) -> Iterator[Path]:
    """Yield a temporary path in `target`'s folder to write to; on success it is flushed to disk and
    renamed onto `target`, on any failure (an exception, Ctrl-C) removed. The temporary name keeps
    the target's suffix, so writers that choose the format by suffix can be given it."""
    target = Path(target)
    check_output_file(target)
    try:
        fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f"{TEMP_TAG}{target.suffix}",
                                    dir=target.parent)
    except OSError as e:
        raise NavinterpError(f"{target}: cannot write: {e.strerror}") from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except OSError as e:
        raise NavinterpError(f"{target}: cannot write: {e.strerror or e}") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def write_text(target: str | Path, text: str) -> Path:
    """`Path.write_text(text, encoding="utf-8")`, atomically."""
    target = Path(target)
    with atomic_write(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return target


def sha256(path: str | Path) -> str:
    """The hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            h.update(chunk)
    return h.hexdigest()
