"""Ctrl-C, SIGTERM and temporary folders: one orderly stop for every command.

* :func:`install` (the CLI calls it first thing) makes SIGINT and SIGTERM raise
  :class:`Interrupted` (a ``KeyboardInterrupt`` that knows its signal), so ``finally``
  blocks and context managers run on both; the :mod:`atexit` sweep of :func:`temporary`
  folders covers any other way out.
* :func:`deferred` is a region where a signal only *records* the request (code that calls
  into an FMU must not be interrupted half way: a ``KeyboardInterrupt`` raised inside a
  pythonfmu FMU's Python code becomes a failed FMI call). Code in the region polls
  :func:`requested` at safe points or calls :func:`check`; a second signal raises at once.
  Outside the CLI (the Python API) the region installs the handler for its duration only
  (and a signal the process ignores stays ignored).
* :func:`temporary` registers a folder to be removed at exit however the process ends
  (short of SIGKILL); :func:`release` unregisters it once it is removed or kept.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import signal
import threading

SIGNALS = ("SIGINT", "SIGTERM")

#: exit status of a command interrupted by each signal (128 + signal number)
EXIT_STATUS = {"SIGINT": 130, "SIGTERM": 143}


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; :attr:`signal` is its name."""

    def __init__(self, signal_name: str = "SIGINT"):
        super().__init__(signal_name)
        self.signal = signal_name

    @property
    def exit_status(self) -> int:
        return EXIT_STATUS.get(self.signal, 130)


_requested: str | None = None   # the first signal of the current region (or run)
_depth = 0                      # nesting of deferred() regions
_temporaries: set[str] = set()


def _handler(signum, frame):
    global _requested
    name = signal.Signals(signum).name
    first = _requested is None
    if first:
        _requested = name
    if _depth == 0 or not first:
        raise Interrupted(name)


def install() -> dict:
    """SIGINT and SIGTERM raise :class:`Interrupted` from now on (a signal the process
    ignores stays ignored). Returns the handlers replaced, for :func:`restore`."""
    old = {}
    if threading.current_thread() is not threading.main_thread():
        return old
    for name in SIGNALS:
        sig = getattr(signal, name)
        with contextlib.suppress(ValueError, OSError):
            prev = signal.getsignal(sig)
            if prev is not signal.SIG_IGN and prev is not _handler:
                signal.signal(sig, _handler)
                old[sig] = prev
    return old


_boot = False


def defer_until_main() -> None:
    """The console script's first line: handlers installed, and a signal only recorded
    until :func:`end_boot` (called by ``main``, which then acts on it)."""
    global _depth, _boot
    install()
    if not _boot:
        _boot = True
        _depth += 1


def end_boot() -> None:
    global _depth, _boot
    if _boot:
        _boot = False
        _depth -= 1


def restore(old: dict) -> None:
    """Put back the handlers :func:`install` replaced."""
    for sig, prev in old.items():
        with contextlib.suppress(ValueError, OSError, TypeError):
            signal.signal(sig, prev)


def ignore() -> None:
    """Ignore SIGINT and SIGTERM from now on (while a process reports and exits)."""
    if threading.current_thread() is threading.main_thread():
        for name in SIGNALS:
            with contextlib.suppress(ValueError, OSError):
                signal.signal(getattr(signal, name), signal.SIG_IGN)


def requested() -> str | None:
    """The signal that asked the current run to stop (``"SIGINT"``, ``"SIGTERM"``), or
    None."""
    return _requested


def check() -> None:
    """Raise :class:`Interrupted` if a stop was requested (a safe point)."""
    if _requested is not None:
        raise Interrupted(_requested)


def clear() -> None:
    """Forget a recorded request (the next run starts afresh)."""
    global _requested
    _requested = None


@contextlib.contextmanager
def deferred():
    """A region in which SIGINT/SIGTERM only record the request (see the module doc).

    Entering the outermost region forgets an earlier request; the request stays readable
    after the region (:func:`requested`) for the caller to act on.
    """
    global _depth
    old = {}
    if _depth == 0:
        clear()
    old = install()
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        restore(old)


def temporary(path) -> str:
    """Register ``path`` (a folder or file) for removal at exit; returns it as str."""
    p = os.fspath(path)
    _temporaries.add(p)
    return p


def release(path) -> None:
    """Unregister ``path`` (it has been removed or moved into place)."""
    _temporaries.discard(os.fspath(path))


def remove(path) -> None:
    """Remove a :func:`temporary` folder or file now and unregister it."""
    p = os.fspath(path)
    if os.path.isdir(p) and not os.path.islink(p):
        shutil.rmtree(p, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            os.unlink(p)
    release(p)


def _sweep() -> None:
    for p in list(_temporaries):
        remove(p)


# the Python API gets the sweep too (FMU unzip folders of a process that exits mid-run)
atexit.register(_sweep)
