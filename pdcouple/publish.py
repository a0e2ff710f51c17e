"""Write a run's output files into a directory all together, or not at all.

:func:`publish` is how ``pdcouple run SCENE --out DIR`` (and anything else that writes a set of
results) puts its files in place. A set of tables, figures and a JSON document that describe one
run must never be mixed with those of another run, so publishing is all or nothing:

1. Check before writing anything: ``DIR`` is (or can become) a directory, every name is a plain
   file name, no target is a directory, and neither ``DIR`` nor an existing target is read-only.
   "Read-only" means ``os.access`` says no *or* no write permission bit is set: a file or
   directory someone marked read-only (``chmod a-w``) is refused even when the process could
   override it (as root can), the way ``rm`` asks before removing a write-protected file.
2. Stage every file in one temporary directory inside ``DIR`` (same file system, so each move is
   an atomic ``os.replace``). Files are created with mode 0o666 filtered by the umask, as
   ``open()`` would (0644 under umask 022), not tempfile's private 0600.
3. Move them into place one by one; before a file is replaced its previous version is kept in
   the staging directory (a hard link, else a copy).
4. On any failure or interruption, roll back: every file already moved is restored to its
   previous version or removed if it is new, the staging directory is removed, and ``DIR`` too
   if this call created it. An ``OSError`` becomes ``InputError("--out", ...)``.

Readers see each target either old or new (every move is atomic); the set as a whole is
consistent once :func:`publish` returns, or is left as it was.
"""
from __future__ import annotations

import os
import shutil
import stat
import tempfile
from pathlib import Path

from pdcouple.symbolic.errors import InputError

STAGE_PREFIX = ".pdcouple-publish-"
WRITE_BITS = stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH


def _writable(path: Path, mode: int) -> bool:
    return bool(mode & WRITE_BITS) and os.access(path, os.W_OK)


def _check_name(name: str) -> None:
    bad = (not name or name in (".", "..") or "/" in name or "\0" in name
           or (os.altsep is not None and os.altsep in name) or os.sep in name or name.startswith(STAGE_PREFIX))
    if bad:
        raise InputError("--out", f"{name!r} is not a plain file name")


def check_targets(directory: Path, names) -> None:
    """Refuse (InputError "--out") before anything is written; see the module docstring, step 1."""
    for name in names:
        _check_name(name)
    try:
        info = directory.stat()
    except (FileNotFoundError, NotADirectoryError):
        parent = next((p for p in directory.parents if p.exists()), None)
        if parent is not None and not parent.is_dir():
            raise InputError("--out", f"cannot create {directory}: {parent} is not a directory") from None
        if parent is not None and not _writable(parent, parent.stat().st_mode):
            raise InputError("--out", f"cannot create {directory}: {parent} is read-only") from None
        return
    except OSError as exc:
        raise InputError("--out", f"cannot use {directory}: {exc.strerror}") from None
    if not stat.S_ISDIR(info.st_mode):
        raise InputError("--out", f"{directory} exists and is not a directory")
    if not _writable(directory, info.st_mode) or not os.access(directory, os.X_OK):
        raise InputError("--out", f"the directory {directory} is read-only")
    for name in names:
        target = directory / name
        try:
            mode = target.lstat().st_mode
        except FileNotFoundError:
            continue
        except OSError as exc:
            raise InputError("--out", f"cannot use {target}: {exc.strerror}") from None
        if stat.S_ISDIR(mode):
            raise InputError("--out", f"{target} is a directory; remove it or choose another --out")
        if not stat.S_ISLNK(mode) and not _writable(target, mode):
            raise InputError("--out", f"{target} is read-only; make it writable or choose another --out")


def _write(path: Path, data: bytes) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    with os.fdopen(fd, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())


def _keep_previous(target: Path, backup: Path) -> bool:
    """Keep the file now at ``target`` as ``backup``; False when there is none."""
    try:
        mode = target.lstat().st_mode
    except FileNotFoundError:
        return False
    try:
        os.link(target, backup, follow_symlinks=False)
    except OSError:
        if stat.S_ISLNK(mode):
            os.symlink(os.readlink(target), backup)
        else:
            shutil.copy2(target, backup)
    return True


def _created_directories(directory: Path) -> list[Path]:
    return [p for p in (directory, *directory.parents) if not p.exists()]


def publish(directory, files: dict[str, bytes]) -> list[str]:
    """Write ``files`` ({name: bytes}) into ``directory`` all together, or change nothing.

    Returns the paths written, in the order of ``files``. Raises ``InputError("--out", ...)``
    when a target cannot be written (checked first: nothing is written) or when writing fails
    (everything already moved is rolled back and no temporary is left).
    """
    directory = Path(directory)
    check_targets(directory, list(files))
    created = _created_directories(directory)
    stage = None
    published: list[tuple[Path, Path | None]] = []
    try:
        directory.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=STAGE_PREFIX, dir=directory))
        staged = []
        for index, (name, data) in enumerate(files.items()):
            path = stage / f"{index}.new"
            _write(path, bytes(data))
            staged.append((path, directory / name, stage / f"{index}.old"))
        for path, target, backup in staged:
            previous = backup if _keep_previous(target, backup) else None
            os.replace(path, target)
            published.append((target, previous))
    except BaseException as exc:
        _roll_back(published)
        _clean(stage, created)
        if isinstance(exc, OSError):
            raise InputError("--out", f"cannot write under {directory}: {exc.strerror or exc}; "
                                      f"nothing was changed") from None
        raise
    _finish(stage)
    return [str(target) for target, _ in published]


def _finish(stage: Path) -> None:
    """Remove the staging directory after a complete publication. The result is in place, so an
    interrupt or a failing call here does not undo it: the removal is retried and completed."""
    for _ in range(3):
        try:
            _clean(stage, [])
        except BaseException:       # noqa: BLE001 - the files are published; finish tidying up
            continue
        if not stage.exists():
            return


def _roll_back(published: list[tuple[Path, Path | None]]) -> None:
    for target, previous in reversed(published):
        try:
            if previous is not None:
                os.replace(previous, target)
            else:
                os.unlink(target)
        except OSError:
            pass


def _clean(stage: Path | None, created: list[Path]) -> None:
    if stage is not None:
        shutil.rmtree(stage, ignore_errors=True)
        if stage.exists():                 # one failed call inside rmtree: remove it entry by entry
            for entry in stage.iterdir():
                try:
                    entry.unlink()
                except OSError:
                    pass
            try:
                stage.rmdir()
            except OSError:
                pass
    for path in created:
        try:
            path.rmdir()
        except OSError:
            break
