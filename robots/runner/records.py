"""The records file: a JSON-lines stream, one line per finished job, fsync'ed, resumable.

Format (version 1), one JSON object per line, UTF-8, ``\\n``-terminated:

- line 1, the header: ``{"type": "header", "format": "manifold-rrt/runner-records",
  "version": 1, "sweep": "<sweep id>", "n_jobs": 60}``;
- then one line per finished job (see :meth:`JobRecord.to_json`): ``{"type": "record",
  "job_id": ..., "params_hash": ..., "status": "ok" | "failed", "attempts": 1, "error": null,
  "wall_time_s": 0.12, "record": {...}}``. When a job appears twice (a failed job run again on
  resume), the last line wins.

Each line is written with one ``write`` on an ``O_APPEND`` descriptor and fsync'ed, so a crash
leaves at most one torn last line (no ``\\n``); it is detected and cut off when the file is
resumed. Damage anywhere else is refused.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Sequence
from pathlib import Path

from .errors import RecordsMismatchError, RunnerError
from .jobs import Job, JobRecord

FORMAT = "manifold-rrt/runner-records"
VERSION = 1


def _open_append(path: Path) -> int:
    flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
    try:
        return os.open(path, flags, 0o666)
    except OSError as e:
        raise RunnerError(f"cannot open the records file {path} for appending: {e}") from None


def _lock(path: Path) -> int:
    """Lock ``.<name>.lock`` beside the records file, so that two runs never share it."""
    import fcntl

    if path.parent.is_symlink():
        raise RunnerError(f"the records folder {path.parent} is a symlink; refusing to follow it")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(
            path.with_name(f".{path.name}.lock"),
            os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0),
            0o666,
        )
    except OSError as e:
        raise RunnerError(f"cannot create the lock beside the records file {path}: {e}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise RunnerError(f"records file {path} is in use by another run") from None
    return fd


def _header(sweep: str, n_jobs: int) -> dict:
    return {
        "type": "header", "format": FORMAT, "version": VERSION, "sweep": sweep, "n_jobs": n_jobs
    }  # fmt: skip


def read_records(path: str | os.PathLike) -> tuple[dict | None, list[JobRecord], int | None]:
    """Parse a records file.

    Returns:
        The header (None for an empty file or a torn header), the records in file order, and
        the byte length of the valid part when the last line is torn (None when it is intact).

    Raises:
        RecordsMismatchError: a line other than the last is not a valid record, or the header
            is not a runner header.
    """
    path = Path(path)
    if path.is_symlink():
        raise RecordsMismatchError(f"records file {path} is a symlink; refusing to follow it")
    data = path.read_bytes()
    lines = data.split(b"\n")
    tail = lines.pop()  # b"" when the file ends in a newline
    valid_len = len(data) - len(tail)
    torn = bool(tail)
    parsed: list[dict] = []
    for i, line in enumerate(lines):
        try:
            obj = json.loads(line)
            if not isinstance(obj, dict):
                raise ValueError("not an object")
        except ValueError:
            if i == len(lines) - 1 and not torn:  # a complete but garbled last line: torn too
                torn = True
                valid_len -= len(line) + 1
                break
            raise RecordsMismatchError(
                f"records file {path}: line {i + 1} is not valid JSON; it is damaged (not a "
                "torn last line from a crash): move it away to start afresh"
            ) from None
        parsed.append(obj)
    if not parsed:
        return None, [], valid_len if torn else None
    header, body = parsed[0], parsed[1:]
    if header.get("type") != "header" or header.get("format") != FORMAT:
        raise RecordsMismatchError(f"{path} is not a runner records file (no runner header)")
    if header.get("version") != VERSION:
        raise RecordsMismatchError(
            f"{path}: records format version {header.get('version')!r}, this runner reads "
            f"version {VERSION}"
        )
    records = []
    for i, obj in enumerate(body, start=2):
        try:
            if obj.get("type") != "record":
                raise KeyError("type")
            records.append(JobRecord.from_json(obj))
        except (KeyError, TypeError, ValueError) as e:
            raise RecordsMismatchError(f"{path}: line {i} is not a job record ({e})") from None
    return header, records, valid_len if torn else None


class RecordsFile:
    """An open records file that :func:`robots.runner.run_jobs` appends to.

    Use :meth:`open` to create or resume one.
    """

    def __init__(self, path: Path, fd: int, previous: dict[str, JobRecord], torn: bool):
        self.path = path
        self._fd = fd
        self._lock_fd = -1
        self.previous = previous
        self.dropped_torn_line = torn

    @classmethod
    def open(
        cls, path: str | os.PathLike, *, sweep: str, jobs: Sequence[Job], resume: bool
    ) -> RecordsFile:
        """Create a fresh records file, or resume one after checking it belongs to this sweep.

        Args:
            path: the JSON-lines file.
            sweep: this sweep's identity (see ``RunnerConfig.sweep``).
            jobs: this sweep's jobs; a resumed record must name one of them, with the same
                params hash.
            resume: keep an existing file's records; False replaces the file.

        Raises:
            RecordsMismatchError: the file is from another sweep, names unknown jobs or other
                params, or is damaged before its last line.
            RunnerError: another run holds the file (a ``.<name>.lock`` beside it is locked).
        """
        path = Path(path)
        lock_fd = _lock(path)
        try:
            store = cls._open(path, sweep=sweep, jobs=jobs, resume=resume)
        except BaseException:
            os.close(lock_fd)
            raise
        store._lock_fd = lock_fd
        return store

    @classmethod
    def _open(cls, path: Path, *, sweep: str, jobs: Sequence[Job], resume: bool) -> RecordsFile:
        if path.is_symlink():
            raise RunnerError(f"records file {path} is a symlink; refusing to follow it")
        if path.exists() and not path.is_file():
            raise RunnerError(f"records path {path} exists and is not a file")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise RunnerError(f"cannot create the records folder {path.parent}: {e}") from None
        header = records = torn_len = None
        if resume and path.exists():
            header, records, torn_len = read_records(path)
        if header is None:  # fresh, empty or only a torn header: (re)write the header
            tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
            tmp.unlink(missing_ok=True)
            fd = _open_append(tmp)
            try:
                os.write(fd, (json.dumps(_header(sweep, len(jobs))) + "\n").encode())
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(tmp, path)
            if torn_len is not None:
                warnings.warn(f"{path}: dropped a torn header line", stacklevel=3)
            return cls(path, _open_append(path), {}, torn_len is not None)
        if header.get("sweep") != sweep:
            raise RecordsMismatchError(
                f"{path} holds records of sweep {header.get('sweep')!r}, not of this sweep "
                f"{sweep!r}",
                other_run=True,
            )
        by_id = {j.id: j.params_hash for j in jobs}
        previous: dict[str, JobRecord] = {}
        for rec in records:
            if rec.job_id not in by_id:
                raise RecordsMismatchError(
                    f"{path} holds a record of job {rec.job_id!r}, which this sweep does not have",
                    other_run=True,
                )
            if rec.params_hash != by_id[rec.job_id]:
                raise RecordsMismatchError(
                    f"{path}: job {rec.job_id!r} was recorded with params hash "
                    f"{rec.params_hash}, this sweep has {by_id[rec.job_id]}: a different sweep",
                    other_run=True,
                )
            previous[rec.job_id] = rec  # the last line wins
        if torn_len is not None:
            warnings.warn(f"{path}: dropped a torn last line (a crash while writing)", stacklevel=3)
            with open(path, "r+b") as f:
                f.truncate(torn_len)
                f.flush()
                os.fsync(f.fileno())
        return cls(path, _open_append(path), previous, torn_len is not None)

    def append(self, record: JobRecord) -> None:
        """Append one record as one line; flushed and fsync'ed before returning."""
        line = (json.dumps(record.to_json()) + "\n").encode()
        n = os.write(self._fd, line)
        if n != len(line):  # regular files do not write short, unless the disk is full
            raise RunnerError(f"short write to {self.path} ({n} of {len(line)} bytes)")
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1
        if self._lock_fd >= 0:
            os.close(self._lock_fd)  # releases the lock
            self._lock_fd = -1

    def __enter__(self) -> RecordsFile:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
