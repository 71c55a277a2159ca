"""Writing results atomically: a reader never sees a half-written file, and a crash mid-write
leaves the previous file in place. And checking where results will go before the work starts
(:func:`file_problem`, :func:`directory_problem`): the command line refuses a bad output path
at parse time, naming the flag, instead of failing after the work is done."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any


def write_atomic(path: str | os.PathLike, content: str | bytes) -> Path:
    """Write ``content`` to ``path`` through a temporary file in the same directory."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; results are for everyone to read
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(content.encode() if isinstance(content, str) else content)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    return write_atomic(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def save_figure(figure, path: str | os.PathLike, **kwargs) -> Path:
    """``figure.savefig`` to ``path`` atomically (format from the suffix)."""
    import io

    path = Path(path)
    buffer = io.BytesIO()
    figure.savefig(buffer, format=path.suffix.lstrip(".") or "png", **kwargs)
    return write_atomic(path, buffer.getvalue())


def _writable(directory: Path) -> str | None:
    """Why nothing can be written into an existing directory, or None (tried, not guessed: a
    read-only file system or missing permission both show)."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".hut-write-check.", dir=directory)
    except OSError as error:
        return f"cannot write into {directory} ({error.strerror})"
    os.close(fd)
    os.unlink(probe)
    return None


def file_problem(path: str | os.PathLike, suffixes: tuple[str, ...] = ()) -> str | None:
    """What is wrong with writing a file at ``path``, or None.

    The file's directory must exist already (a file flag never creates directories), be a
    directory and be writable; ``path`` must not be a directory; its suffix must be one of
    ``suffixes`` when they are given.
    """
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        return f"{path}: give a {' or '.join(suffixes)} file"
    if path.is_dir():
        return f"{path} is a directory; give a file name"
    parent = path.parent
    if not parent.exists():
        return f"{path}: its directory {parent} does not exist; create it first or give another path"
    if not parent.is_dir():
        return f"{path}: {parent} is not a directory"
    return _writable(parent)


def directory_problem(path: str | os.PathLike) -> str | None:
    """What is wrong with writing into the directory ``path`` (created when missing, with its
    parents), or None: it must not be a file, and its nearest existing ancestor must be a
    writable directory."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        return f"{path} is a file; give a directory"
    ancestor = path
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"{path}: {ancestor} is a file, not a directory"
    return _writable(ancestor)
