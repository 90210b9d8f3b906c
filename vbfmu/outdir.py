"""Where a command's results go: checked before any work, written whole or not at all.

One rule for every command that writes a result folder (``run``, ``compare``,
``convergence``, ``sweep``, ``modal``, ``demo``):

1. Before any work, :meth:`ResultDir.prepare` checks the target: not a file, its nearest
   existing parent a folder we can write into (a temporary folder is really created
   there), and either absent, empty, or - with ``overwrite`` - a folder vbfmu wrote
   (its :data:`MARKER` file is there). It takes a lock beside the target, so a second
   vbfmu process writing the same folder is refused at once, naming the first.
2. Everything is written into a fresh temporary folder beside the target
   (``.<name>.tmp-<random>``).
3. :meth:`ResultDir.commit` renames it into place (an old folder is first moved aside,
   then removed). Any other ending - an exception, Ctrl-C, SIGTERM - removes the
   temporary folder, and the target stays as it was.

A problem found by :meth:`~ResultDir.prepare` is a :class:`~vbfmu.errors.ConfigError`
naming the path and the option (exit status 2: nothing was done).
:func:`check_writable_dir` is the same check for a folder that is a cache written file by
file (``build --out``, ``--fmu-dir``).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import tempfile
import time
from pathlib import Path

from . import interrupts
from .errors import ConfigError

#: file in every result folder vbfmu writes; ``--overwrite`` replaces only such folders
MARKER = ".vbfmu-result"


def _nearest_existing(p: Path) -> Path:
    for a in [p, *p.parents]:
        if os.path.lexists(a):
            return a
    return Path(".")


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def check_target(path, key: str = "--out") -> Path:
    """Check that ``path`` can become a folder: not a file, and inside a folder (or a chain
    of folders still to be made) that we may write into. Returns it as a Path; nothing is
    created.

    Raises
    ------
    ConfigError
        Naming the path and ``key``.
    """
    p = Path(os.path.expanduser(os.fspath(path)))
    if str(path) == "" or "\0" in str(path):
        raise ConfigError("not a usable folder name", repr(str(path)), key)
    if os.path.lexists(p) and not p.is_dir():
        raise ConfigError("is a file, not a folder; give another path", str(p), key)
    base = _nearest_existing(p.parent if not p.exists() else p)
    if not base.is_dir():
        raise ConfigError(f"cannot create a folder here: {base} is a file", str(p), key)
    if not os.access(base, os.W_OK | os.X_OK):
        raise ConfigError(f"cannot write into {base}: permission denied", str(p), key)
    try:  # os.access says yes to root everywhere: try it (and leave nothing)
        os.rmdir(tempfile.mkdtemp(dir=base, prefix=".vbfmu-probe-"))
    except OSError as exc:
        raise ConfigError(f"cannot write into {base}: {_why(exc)}", str(p), key) from None
    return p


def check_file_target(path, key: str = "--out", overwrite: bool = True) -> Path:
    """A file to be written (atomically, by its writer): not a folder, and its folder one
    we can create and write into; with ``overwrite=False`` not an existing file either.
    Nothing is created."""
    p = Path(os.path.expanduser(os.fspath(path)))
    if p.is_dir():
        raise ConfigError("is a folder, not a file; give a file name", str(p), key)
    if not overwrite and (p.exists() or p.is_symlink()):
        raise ConfigError("exists; give --overwrite to replace it, or another path",
                          str(p), key)
    folder = p.parent if str(p.parent) else Path(".")
    try:
        check_target(folder, key)
    except ConfigError as exc:  # name the file the user gave, and what is wrong with its folder
        raise ConfigError(f"its folder {folder}: {exc.reason}", str(p), key) from None
    return p


def check_writable_dir(path, key: str = "--out") -> Path:
    """:func:`check_target`, then create the folder and prove it writable (a cache folder
    written file by file, e.g. the FMU folder)."""
    p = check_target(path, key)
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p, prefix=".vbfmu-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ConfigError(f"cannot write here: {_why(exc)}", str(p), key) from None
    return p


class _Lock:
    """An exclusive ``flock`` on ``<parent>/.<name>.lock``, removed when released."""

    def __init__(self, target: Path, wait: bool, key: str = "--out"):
        self.target = target
        self.key = key
        self.path = target.parent / f".{target.name}.lock"
        self.wait = wait
        self.fd = None

    def acquire(self) -> None:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | (0 if self.wait else fcntl.LOCK_NB))
            except BlockingIOError:
                owner = os.read(fd, 200).decode("ascii", "replace").strip() or "?"
                os.close(fd)
                raise ConfigError(
                    f"another vbfmu process (pid {owner}) is writing this folder; wait "
                    "for it to finish or choose another folder", str(self.target),
                    self.key) from None
            except BaseException:
                os.close(fd)
                raise
            # the file may have been removed by the previous holder after we opened it
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self.fd = fd
        interrupts.temporary(self.path)

    def release(self) -> None:
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        interrupts.release(self.path)
        os.close(self.fd)
        self.fd = None


@contextlib.contextmanager
def locked(target, wait: bool = True):
    """Hold the lock of ``target`` (a file or folder path) for the block; ``wait``: block
    until a concurrent holder is done (else refuse at once with a ConfigError)."""
    lk = _Lock(Path(target), wait)
    lk.acquire()
    try:
        yield
    finally:
        lk.release()


def _is_result_dir(p: Path) -> bool:
    return (p / MARKER).is_file()


class ResultDir:
    """A result folder written whole or not at all (see the module docstring).

    Parameters
    ----------
    path : path-like
        The target folder.
    overwrite : bool
        Replace an existing (non-empty) folder that vbfmu wrote.
    key : str
        The option that named the folder, for messages (``--out``).
    command : str
        Recorded in the marker file.

    Use as a context manager; inside it, write into :attr:`tmp` and call :meth:`commit`.
    Leaving the block without a commit removes :attr:`tmp`.
    """

    def __init__(self, path, overwrite: bool = False, key: str = "--out",
                 command: str = "vbfmu"):
        self.path = Path(os.path.expanduser(os.fspath(path)))
        self.overwrite = overwrite
        self.key = key
        self.command = command
        self.tmp: Path | None = None
        self._lock: _Lock | None = None
        self.committed = False

    # -- before any work ---------------------------------------------------------------
    def check(self) -> None:
        """The checks of :meth:`prepare` that create nothing."""
        p = check_target(self.path, self.key)
        if p.is_dir():
            self._check_existing(p)

    def _check_existing(self, p: Path) -> None:
        try:
            empty = not any(os.scandir(p))
        except OSError as exc:
            raise ConfigError(f"cannot read the folder: {_why(exc)}", str(p), self.key) \
                from None
        if empty:
            return
        if not self.overwrite:
            raise ConfigError("folder exists and is not empty (a previous result?); give "
                              "--overwrite to replace it, or another folder", str(p), self.key)
        if not _is_result_dir(p):
            raise ConfigError(f"folder exists and was not written by vbfmu (no {MARKER} "
                              "file); --overwrite replaces only vbfmu result folders: "
                              "remove it yourself or choose another folder", str(p), self.key)

    def prepare(self) -> ResultDir:
        """Check the target, take its lock and create the temporary folder (raises
        :class:`~vbfmu.errors.ConfigError`)."""
        self.check()
        parent = self.path.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"cannot create {parent}: {_why(exc)}", str(self.path),
                              self.key) from None
        self._lock = _Lock(self.path, wait=False, key=self.key)
        try:
            self._lock.acquire()
        except OSError as exc:
            self._lock = None
            raise ConfigError(f"cannot write into {parent}: {_why(exc)}", str(self.path),
                              self.key) from None
        try:
            self._check_existing(self.path) if self.path.is_dir() else None
            self.tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{self.path.name}.tmp-"))
        except OSError as exc:
            self._release()
            raise ConfigError(f"cannot write into {parent}: {_why(exc)}", str(self.path),
                              self.key) from None
        except BaseException:
            self._release()
            raise
        interrupts.temporary(self.tmp)
        return self

    # -- at the end --------------------------------------------------------------------
    def commit(self, status: str = "success") -> Path:
        """Move the temporary folder into place (replacing an old one); returns the
        target."""
        assert self.tmp is not None, "prepare() first"
        with open(self.tmp / MARKER, "w") as fh:
            json.dump({"command": self.command, "status": status, "pid": os.getpid(),
                       "time": time.strftime("%Y-%m-%dT%H:%M:%S%z")}, fh)
            fh.write("\n")
        os.chmod(self.tmp, 0o777 & ~_umask())  # mkdtemp makes 0700; honour the umask
        old = None
        if self.path.is_dir():
            self._check_existing(self.path)  # nothing foreign appeared meanwhile
            old = self.path.parent / f".{self.path.name}.old-{os.getpid()}"
            interrupts.temporary(old)
            os.rename(self.path, old)
        try:
            os.rename(self.tmp, self.path)
        except OSError as exc:
            if old is not None:
                os.rename(old, self.path)
                interrupts.release(old)
            if exc.errno in (errno.EEXIST, errno.ENOTEMPTY):
                raise ConfigError("folder appeared during the run; the result was not "
                                  "moved into place", str(self.path), self.key) from None
            raise
        interrupts.release(self.tmp)
        self.tmp = None
        if old is not None:
            interrupts.remove(old)
        self.committed = True
        self._release()
        return self.path

    def discard(self) -> None:
        """Remove the temporary folder; the target stays as it was."""
        if self.tmp is not None:
            interrupts.remove(self.tmp)
            self.tmp = None
        self._release()

    def _release(self):
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def final(self, p) -> Path:
        """Where a file written as ``tmp/<p>`` will be once committed."""
        return self.path / Path(p).relative_to(self.tmp) if self.tmp else Path(p)

    def __enter__(self):
        if self.tmp is None:
            self.prepare()
        return self

    def __exit__(self, exc_type, exc, tb):
        if not self.committed:
            self.discard()
        return False


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def prepare_all(dirs) -> contextlib.ExitStack:
    """Prepare several :class:`ResultDir` at once (all checked before any is created);
    an ExitStack that discards the uncommitted ones when closed."""
    dirs = list(dirs)
    for d in dirs:
        d.check()
    stack = contextlib.ExitStack()
    try:
        for d in dirs:
            stack.enter_context(d)
    except BaseException:
        stack.close()
        raise
    return stack


__all__ = ["MARKER", "ResultDir", "check_file_target", "check_target", "check_writable_dir",
           "locked", "prepare_all"]
