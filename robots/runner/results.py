"""Result sets: an experiment's output files written as one set and swapped in at the end.

What an output folder may be (checked by :func:`check_output_dir` before any work): a new
folder, an empty folder, or a result set this project wrote (its ``result_set.json`` manifest
lists every file in it). Any other folder, one holding a single file the manifest does not
list, or a folder inside the installed packages is refused: a user's files are never replaced.

Layout, for an output folder ``<parent>/<name>``:

- ``<parent>/<name>/``: the last complete result set; replaced as a whole, never edited in place.
  It holds the experiment's files, ``records.jsonl`` (a copy of the run's records),
  ``result_set.json`` (format, run id and file list) and the report, written last.
- ``<parent>/.<name>.previous/``: the set that the last commit replaced, kept whole so that a
  user can recover it (``mv .<name>.previous <other name>``). The commit after that deletes
  only the files its manifest lists; anything else found there is kept, renamed
  ``.<name>.previous-<run id>-XXXX``.
- ``<parent>/.<name>.work/``: stable between runs: ``records.jsonl``, the records file that
  :func:`robots.runner.run_jobs` streams to and resumes from, and ``lock`` (one run at a time).
- ``<parent>/.<name>.staging-XXXX/``: the set being written; renamed onto ``<name>`` by
  :meth:`ResultSet.commit` (an atomic exchange with ``renameat2(RENAME_EXCHANGE)`` on Linux;
  elsewhere two renames, so a reader sees the old set, no folder for an instant, or the new set,
  never a mix). A killed run leaves only a staging folder, removed by the next run.

Nothing is ever written into ``<name>`` itself, and a symlink found there is foreign (refused),
so none is ever followed. ``<name>``, the work folder, the previous set and the records file must
not be symlinks themselves.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import os
import shutil
import sys
import tempfile
import time
import uuid
from pathlib import Path, PurePosixPath
from typing import Any

from ..outputs import package_containing
from .errors import OutputDirError, RunnerError

MANIFEST = "result_set.json"
RECORDS = "records.jsonl"
FORMAT = "manifold-rrt.result-set"
FORMAT_VERSION = 1


def _probe_writable(folder: Path) -> None:
    try:
        probe = tempfile.mkdtemp(prefix=".write-probe-", dir=folder)
        os.rmdir(probe)
    except OSError as e:
        raise OutputDirError(f"output location {folder} is not writable: {e.strerror}") from None


def _manifest(folder: Path) -> dict[str, Any] | None:
    """The result-set manifest in ``folder``, or None if there is none this project wrote.

    Sets written before the manifest had a format field (run id, files and report only) are
    recognised too.
    """
    m = folder / MANIFEST
    if m.is_symlink() or not m.is_file():
        return None
    try:
        doc = json.loads(m.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("format", FORMAT) != FORMAT:
        return None
    files, report = doc.get("files"), doc.get("report")
    if not isinstance(files, list) or not isinstance(doc.get("run_id"), str):
        return None
    if not all(_safe_name(f) for f in [*files, report]):  # a tampered list points nowhere else
        return None
    return doc


def _safe_name(name: Any) -> bool:
    """A file name a result set may own: a relative path inside the set, without ``..``."""
    if not isinstance(name, str) or not name or "\\" in name or "\0" in name:
        return False
    p = PurePosixPath(name)
    return not p.is_absolute() and all(part not in ("..", ".", "") for part in p.parts)


def _owned(manifest: dict[str, Any]) -> set[str]:
    return {*manifest["files"], MANIFEST, manifest["report"]}


def foreign_entries(folder: str | os.PathLike, limit: int | None = None) -> list[str]:
    """What in ``folder`` a result set does not own: every file that its manifest does not list
    and every symlink (a set never writes one), relative to ``folder``, sorted; the top-level
    entries if there is no manifest. ``limit`` stops the search after that many (a home folder
    given as ``--out`` is not walked whole)."""
    folder = Path(folder)
    manifest = _manifest(folder)
    if manifest is None:
        with os.scandir(folder) as it:
            return sorted(e.name for _, e in zip(range(limit or sys.maxsize), it, strict=False))
    owned = _owned(manifest)
    foreign: list[str] = []
    for top, dirs, files in os.walk(folder):
        rel = Path(top).relative_to(folder)
        for d in list(dirs):
            if (Path(top) / d).is_symlink():  # os.walk does not descend into links
                foreign.append(os.path.normpath(rel / d))
                dirs.remove(d)
        foreign += [
            os.path.normpath(rel / f)
            for f in files
            if (rel / f).as_posix() not in owned or (Path(top) / f).is_symlink()  # never ours
        ]
        if limit is not None and len(foreign) >= limit:
            break
    return sorted(foreign)[:limit]


def check_output_dir(path: str | os.PathLike, *, create: bool = False) -> Path:
    """Check that ``path`` can receive a result set; call it before any work.

    ``path`` may not exist yet (with ``create``, its parents are created; otherwise nothing is
    written, so it can check a command-line argument), or be an empty folder, or hold a
    result set this project wrote and nothing else. Any other existing folder is refused, so
    a folder of the user's files is never replaced; so is a folder inside the installed
    packages. It must not be a file or a symlink, and both it (if it exists) and its parent
    must be writable (checked by creating and removing a folder, so that this is right for
    root too).

    Returns:
        ``path`` as an absolute path.

    Raises:
        OutputDirError: naming what is wrong.
    """
    out = Path(os.path.abspath(os.fspath(path)))
    if out.is_symlink():
        raise OutputDirError(f"output folder {out} is a symlink; refusing to follow it")
    if out.exists() and not out.is_dir():
        raise OutputDirError(f"output folder {out} exists and is a file, not a folder")
    root = package_containing(out)
    if root is not None:
        raise OutputDirError(
            f"output folder {out} is inside the installed package {root}; choose one outside it"
        )
    if out.is_dir():
        foreign = foreign_entries(out, limit=4)
        if foreign:
            what = "is a result set with files it did not write" if _manifest(out) else (
                "exists and is not a result set of this project")  # fmt: skip
            shown = ", ".join(repr(f) for f in foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise OutputDirError(
                f"output folder {out} {what} ({shown}); refusing to replace them: give a new "
                "or empty folder, or an earlier result set"
            )
    parent = out.parent
    if parent.exists() and not parent.is_dir():
        raise OutputDirError(f"the parent of the output folder, {parent}, is not a folder")
    if create:
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise OutputDirError(f"cannot create the output folder's parent: {e}") from None
    existing = next(p for p in (parent, *parent.parents) if p.exists())
    if not existing.is_dir():
        raise OutputDirError(f"cannot create the output folder {out}: {existing} is a file")
    _probe_writable(existing)
    if out.exists():
        _probe_writable(out)
    return out


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux ``renameat2(RENAME_EXCHANGE)``); False if unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(a))


def _remove_owned(folder: Path) -> list[str]:
    """Delete the files that ``folder``'s manifest lists (links as links), then its empty
    subfolders and itself if empty; returns what was left (foreign entries)."""
    manifest = _manifest(folder)
    if manifest is not None:
        for name in _owned(manifest):
            f = folder / name
            parents = [folder / p for p in PurePosixPath(name).parents if str(p) != "."]
            if any(d.is_symlink() or not d.is_dir() for d in parents):
                continue  # a folder link planted in the set: never delete through it
            if f.is_symlink() or f.is_file():
                f.unlink()
    for top, dirs, _ in os.walk(folder, topdown=False):
        for d in dirs:
            with contextlib.suppress(OSError):  # not empty, or a link to a folder
                if not (Path(top) / d).is_symlink():
                    (Path(top) / d).rmdir()
    with contextlib.suppress(OSError):
        folder.rmdir()
    return foreign_entries(folder) if folder.exists() else []


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class ResultSet:
    """Write an experiment's output files as one set, swapped in by :meth:`commit`.

    Create it before any work (it checks the output folder and locks it against a second run);
    run the sweep with ``records_path=result_set.records_path``; write files with
    :meth:`write_text`, :meth:`write_bytes`, :meth:`write_json` or :meth:`path`; end with
    :meth:`commit`, which writes the report last and swaps the set in. Used as a context manager,
    an exception aborts (the old set stays; the records stay in the work folder for a resume).

    Args:
        out: the output folder.
        report_name: the report's file name, written by :meth:`commit` after every other file.
        run_id: an id for this run, recorded in ``result_set.json`` (default: time and random).

    Raises:
        OutputDirError: ``out`` is unusable (see :func:`check_output_dir`) or in use by a run.
    """

    def __init__(self, out: str | os.PathLike, *, report_name: str = "report.md",
                 run_id: str | None = None):  # fmt: skip
        import fcntl

        self.out = check_output_dir(out, create=True)
        self.report_name = self._check_name(report_name)
        self.run_id = run_id or time.strftime("%Y%m%dT%H%M%S") + "-" + uuid.uuid4().hex[:8]
        parent, name = self.out.parent, self.out.name
        self.work = parent / f".{name}.work"
        if self.work.is_symlink() or (self.work.exists() and not self.work.is_dir()):
            raise OutputDirError(f"work folder {self.work} is a symlink or a file; remove it")
        self.previous = parent / f".{name}.previous"
        if self.previous.is_symlink() or (self.previous.exists() and not self.previous.is_dir()):
            raise OutputDirError(f"{self.previous} is a symlink or a file; remove it")
        self.work.mkdir(exist_ok=True)
        lock_path = self.work / "lock"
        try:
            self._lock_fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666)
        except OSError as e:
            raise OutputDirError(
                f"cannot open the lock file {lock_path} ({e.strerror}); if it is a symlink, "
                "remove it"
            ) from None
        try:
            fcntl.flock(self._lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self._lock_fd)
            raise OutputDirError(f"output folder {self.out} is in use by another run") from None
        self._recover(parent, name)
        self.staging = Path(tempfile.mkdtemp(prefix=f".{name}.staging-", dir=parent))
        self._written: list[str] = []
        self.committed = False

    @property
    def records_path(self) -> Path:
        """The records file for :func:`run_jobs`: stable across runs, outside the swapped set."""
        return self.work / RECORDS

    def _recover(self, parent: Path, name: str) -> None:
        """Finish what killed runs left: restore the old set if a swap was cut in half (or keep
        it as the previous set), and remove staging folders (only this code writes there)."""
        olds = sorted(p for p in parent.glob(f".{name}.old-*") if p.is_dir() and not p.is_symlink())
        if not self.out.exists() and olds:
            os.rename(olds[-1], self.out)
            olds = olds[:-1]
        for old in olds:
            self._keep_previous(old)
        for stale in parent.glob(f".{name}.staging-*"):
            if stale.is_dir() and not stale.is_symlink():
                shutil.rmtree(stale, ignore_errors=True)

    def _keep_previous(self, old: Path) -> None:
        """Make ``old`` the previous set; the one before it loses only the files it owns."""
        if self.previous.exists():
            left = _remove_owned(self.previous)
            if left:
                keep = Path(tempfile.mkdtemp(prefix=f"{self.previous.name}-{self.run_id}-",
                                             dir=self.previous.parent))  # fmt: skip
                os.rename(self.previous, keep)  # onto the empty folder: a unique name
                print(f"note: {keep} keeps {len(left)} file(s) that no result set wrote "
                      f"(first: {left[0]!r})", file=sys.stderr)  # fmt: skip
        os.rename(old, self.previous)

    @staticmethod
    def _check_name(name: str) -> str:
        if not _safe_name(name):
            raise RunnerError(
                f"result file name {name!r} must be a relative path without '..', a backslash "
                "or NUL"
            )
        return str(PurePosixPath(name))

    def _check_open(self) -> None:
        if self.committed or self.staging is None:
            raise RunnerError("this result set is already committed or aborted")

    def path(self, name: str) -> Path:
        """A fresh path in the set for a writer that wants a file name (e.g. ``savefig``)."""
        self._check_open()
        name = self._check_name(name)
        if name == self.report_name:
            raise RunnerError(f"{name!r} is the report: give it to commit(), which writes it last")
        if name in (MANIFEST, RECORDS):
            raise RunnerError(f"{name!r} is written by the result set itself")
        target = self.staging / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if target.is_symlink() or target.exists():
            raise RunnerError(f"{name!r} is already in this result set")
        self._written.append(name)
        return target

    def _write(self, target: Path, data: bytes) -> None:
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
        fd = os.open(target, flags, 0o666)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            os.fsync(fd)
        finally:
            os.close(fd)

    def write_bytes(self, name: str, data: bytes) -> Path:
        target = self.path(name)
        self._write(target, data)
        return target

    def write_text(self, name: str, text: str) -> Path:
        return self.write_bytes(name, text.encode())

    def write_json(self, name: str, obj: Any) -> Path:
        return self.write_text(name, json.dumps(obj, indent=2) + "\n")

    def commit(self, report: str | bytes = "", *, include_records: bool = True) -> Path:
        """Finish the set and swap it in for the old one.

        Writes ``records.jsonl`` (a copy of the work folder's, if ``include_records`` and it
        exists), ``result_set.json``, then the report, fsyncs, and renames the set onto ``out``.

        Returns:
            The output folder.
        """
        self._check_open()
        if include_records and self.records_path.is_file() and not self.records_path.is_symlink():
            self._write(self.staging / RECORDS, self.records_path.read_bytes())
        files = [*self._written, *([RECORDS] if (self.staging / RECORDS).exists() else [])]
        manifest = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "run_id": self.run_id,
            "files": sorted(files),
            "report": self.report_name,
        }
        self._write(self.staging / MANIFEST, (json.dumps(manifest, indent=2) + "\n").encode())
        report = report.encode() if isinstance(report, str) else report
        target = self.staging / self.report_name
        target.parent.mkdir(parents=True, exist_ok=True)
        self._write(target, report)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.staging, 0o777 & ~umask)  # mkdtemp made it 0700
        _fsync_dir(self.staging)
        if self.out.exists():
            added = foreign_entries(self.out)  # files put there during the run are kept
            if _exchange(self.staging, self.out):
                old = self.staging
            else:
                old = self.out.with_name(f".{self.out.name}.old-{self.run_id}")
                os.rename(self.out, old)
                os.rename(self.staging, self.out)
            self._keep_previous(old)
            if added:
                print(f"note: {self.out} held {len(added)} file(s) that no result set wrote "
                      f"(first: {added[0]!r}); they are kept in {self.previous}",
                      file=sys.stderr)  # fmt: skip
        else:
            os.rename(self.staging, self.out)
        _fsync_dir(self.out.parent)
        self.committed = True
        self.staging = None
        self._unlock()
        return self.out

    def abort(self) -> None:
        """Drop the set being written; the old set and the records file stay as they were."""
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None
        self._unlock()

    def _unlock(self) -> None:
        if self._lock_fd >= 0:
            os.close(self._lock_fd)  # releases the flock
            self._lock_fd = -1

    def __enter__(self) -> ResultSet:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.committed:
            return
        left_open = self.staging is not None
        self.abort()
        if exc_type is None and left_open:
            raise RunnerError("a result set left without commit(): call commit(report) or abort()")

    def __del__(self):
        with contextlib.suppress(Exception):
            if not self.committed:
                self.abort()


def read_result_set(out: str | os.PathLike) -> dict[str, Any]:
    """The manifest of the set in ``out`` (format, run id, files, report).

    Raises:
        OutputDirError: ``out`` holds no result set of this project.
    """
    manifest = _manifest(Path(out))
    if manifest is None:
        raise OutputDirError(f"{out} holds no result set ({MANIFEST} missing or foreign)")
    return manifest
