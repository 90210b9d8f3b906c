"""Running ``vbfmu`` the way a user does, and checking what it leaves behind.

Three ways to run the CLI, all through the real entry point :func:`vbfmu.cli.main`:

* :func:`run_inproc` - in this process (fast: no interpreter start-up, no imports);
* :func:`run_forked` - in a forked child, a real process that real signals are sent to
  (at a stage the CLI reports through ``VBFMU_TEST_MARKERS``, see ``vbfmu/_markers.py``);
  forking from this process skips the second or so of imports per try;
* :func:`run_exec` - the installed ``vbfmu`` console script in a new interpreter.

Every run gets its own ``TMPDIR`` (:attr:`Outcome.tmp_left` lists what is left there).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SEED = REPO / "experiments" / "seed_bridge.yaml"
SEED_TEXT = SEED.read_text()
VBFMU = Path(sys.executable).parent / "vbfmu"


@dataclass
class Outcome:
    rc: int
    out: str
    err: str
    tmp_left: list = field(default_factory=list)
    markers: list = field(default_factory=list)


def experiment(folder: Path, replace: dict | None = None, append: str = "",
               name: str = "exp.yaml", raw: bytes | None = None, t_end: float | None = 0.2,
               backend: str | None = "inprocess") -> Path:
    """The seed experiment with text replaced (``{old: new}``), a short end time and the
    in-process backend unless told otherwise; or ``raw`` bytes as the file."""
    p = Path(folder) / name
    if raw is not None:
        p.write_bytes(raw)
        return p
    text = SEED_TEXT
    for old, new in (replace or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    if t_end is not None:
        assert "time:\n  output_dt: 0.01" in text
        text = text.replace("time:\n  output_dt: 0.01",
                            f"time:\n  t_end: {t_end}\n  output_dt: 0.01")
    if backend is not None:
        text += f"fmu:\n  backend: {backend}\n"
    p.write_text(text + append)
    return p


def _tmpdir(base: Path) -> Path:
    d = Path(base) / f"tmpdir-{time.monotonic_ns()}"
    d.mkdir(parents=True)
    return d


@contextlib.contextmanager
def _environment(tmpdir: Path, env: dict | None):
    saved = dict(os.environ)
    saved_tempdir = tempfile.tempdir
    os.environ["TMPDIR"] = str(tmpdir)
    os.environ.update(env or {})
    tempfile.tempdir = None
    try:
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)
        tempfile.tempdir = saved_tempdir


def run_inproc(argv, cwd: Path, env: dict | None = None) -> Outcome:
    """``vbfmu argv`` in this process, with cwd and a fresh TMPDIR under ``cwd``."""
    from vbfmu.cli import main

    tmpdir = _tmpdir(Path(cwd) / ".t")
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    try:
        os.chdir(cwd)
        with _environment(tmpdir, env), contextlib.redirect_stdout(out), \
                contextlib.redirect_stderr(err):
            rc = main([str(a) for a in argv])
    finally:
        os.chdir(old)
    return Outcome(rc, out.getvalue(), err.getvalue(), sorted(os.listdir(tmpdir)))


def _wait_marker(path: Path, stage: str, pid: int, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            if stage in path.read_text().split():
                return True
        except FileNotFoundError:
            pass
        done, _ = os.waitpid(pid, os.WNOHANG)
        if done:
            return False
        time.sleep(0.002)
    return False


def preload() -> None:
    """Import what the commands import, so each forked try starts at once."""
    import vbfmu.analysis.comfort  # noqa: F401
    import vbfmu.analysis.compare  # noqa: F401
    import vbfmu.analysis.sweep  # noqa: F401
    import vbfmu.cli
    import vbfmu.config  # noqa: F401
    import vbfmu.cosim  # noqa: F401
    import vbfmu.cosim.inprocess  # noqa: F401
    import vbfmu.fmu  # noqa: F401
    import vbfmu.monolithic  # noqa: F401
    import vbfmu.output  # noqa: F401
    import vbfmu.scenario  # noqa: F401

    vbfmu.cli._parser()
    from vbfmu.config.experiment import experiment_model

    experiment_model()


class Forked:
    """A ``vbfmu`` child process started by :func:`spawn_forked`."""

    def __init__(self, pid, base, tmpdir, markers, argv, timeout):
        self.pid, self.base, self.tmpdir, self.markers = pid, base, tmpdir, markers
        self.argv, self.timeout = argv, timeout

    def reached(self, stage: str, timeout: float | None = None) -> bool:
        return _wait_marker(self.markers, stage, self.pid, timeout or self.timeout)

    def signal(self, sig) -> None:
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.pid, sig)

    def wait(self) -> Outcome:
        end = time.monotonic() + self.timeout
        while True:
            done, status = os.waitpid(self.pid, os.WNOHANG)
            if done:
                break
            if time.monotonic() > end:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
                raise AssertionError(f"vbfmu {self.argv} did not end within {self.timeout} s")
            time.sleep(0.005)
        rc = os.waitstatus_to_exitcode(status)
        got = self.markers.read_text().split() if self.markers.exists() else []
        return Outcome(rc, (self.base / "stdout").read_text(),
                       (self.base / "stderr").read_text(), sorted(os.listdir(self.tmpdir)),
                       got)


def spawn_forked(argv, cwd: Path, env: dict | None = None, pause: str | None = None,
                 timeout: float = 60.0) -> Forked:
    """Start ``vbfmu argv`` in a forked child (see the module docstring); ``pause``:
    ``"stage:seconds"`` to hold there."""
    from vbfmu import interrupts
    from vbfmu.cli import main

    preload()
    base = _tmpdir(Path(cwd) / ".t")
    tmpdir = base / "tmp"
    tmpdir.mkdir()
    markers = base / "markers"
    env = {**(env or {}), "VBFMU_TEST_MARKERS": str(markers)}
    if pause:
        env["VBFMU_TEST_PAUSE"] = pause
    outf, errf = base / "stdout", base / "stderr"
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: the CLI as a process of its own
        rc = 99
        try:
            os.setpgid(0, 0)
            os.chdir(cwd)
            os.environ["TMPDIR"] = str(tmpdir)
            os.environ.update(env)
            tempfile.tempdir = None
            fo = os.open(outf, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
            fe = os.open(errf, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
            os.dup2(fo, 1)
            os.dup2(fe, 2)
            sys.stdout = io.TextIOWrapper(os.fdopen(1, "wb", 0), write_through=True)
            sys.stderr = io.TextIOWrapper(os.fdopen(2, "wb", 0), write_through=True)
            for s in (signal.SIGINT, signal.SIGTERM):
                signal.signal(s, signal.SIG_DFL)  # as a fresh process has them
            rc = main([str(a) for a in argv])
        except BaseException:  # noqa: BLE001 - what escapes main is a defect: show it
            import traceback

            traceback.print_exc()
            rc = 98
        finally:
            interrupts._sweep()  # what atexit does for the console script
            with contextlib.suppress(Exception):
                sys.stdout.flush()
                sys.stderr.flush()
            os._exit(rc)
    return Forked(pid, base, tmpdir, markers, argv, timeout)


def run_forked(argv, cwd: Path, env: dict | None = None, stage: str | None = None,
               sig=signal.SIGINT, delay: float = 0.0, pause: str | None = None,
               timeout: float = 60.0) -> Outcome:
    """``vbfmu argv`` in a forked child; with ``stage``, send ``sig`` once the child has
    reported reaching it (``delay`` s later)."""
    child = spawn_forked(argv, cwd, env, pause, timeout)
    if stage is not None:
        ok = child.reached(stage)
        if ok:
            if delay:
                time.sleep(delay)
            child.signal(sig)
    o = child.wait()
    if stage is not None:
        assert ok, f"stage {stage!r} not reached (markers {o.markers}, rc {o.rc}): {o.err}"
    return o


def run_exec(argv, cwd: Path, env: dict | None = None, sig_after: float | None = None,
             sig=signal.SIGINT, stage: str | None = None, timeout: float = 120.0) -> Outcome:
    """The ``vbfmu`` console script in a new interpreter; ``sig`` after ``sig_after``
    seconds, or once ``stage`` is reached."""
    base = _tmpdir(Path(cwd) / ".t")
    tmpdir = base / "tmp"
    tmpdir.mkdir()
    markers = base / "markers"
    full = {**os.environ, **(env or {}), "TMPDIR": str(tmpdir),
            "VBFMU_TEST_MARKERS": str(markers)}
    p = subprocess.Popen([str(VBFMU), *map(str, argv)], cwd=cwd, env=full,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if stage is not None:
        assert _wait_marker(markers, stage, p.pid, timeout), "stage not reached"
        p.send_signal(sig)
    elif sig_after is not None:
        time.sleep(sig_after)
        p.send_signal(sig)
    out, err = p.communicate(timeout=timeout)
    got = markers.read_text().split() if markers.exists() else []
    return Outcome(p.returncode, out, err, sorted(os.listdir(tmpdir)), got)


# -- what is on disk ---------------------------------------------------------------------
def one_line(err: str, *words) -> str:
    """stderr is exactly one line, no traceback, containing every word; returns it."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert "Traceback" not in err, err
    assert len(lines) == 1, err
    for w in words:
        assert str(w) in lines[0], (w, lines[0])
    return lines[0]


def nothing_at(path: Path) -> None:
    """Nothing was written: no folder, and no temporary or lock file beside it."""
    path = Path(path)
    assert not path.exists(), sorted(os.listdir(path)) if path.is_dir() else path
    assert_no_debris(path.parent, path.name)


def assert_no_debris(parent: Path, name: str) -> None:
    if parent.is_dir():
        debris = [p for p in os.listdir(parent) if p.startswith(f".{name}.")]
        assert not debris, debris


def summary(path: Path) -> dict:
    return json.loads((Path(path) / "summary.json").read_text())


def complete_run(path: Path, plots: bool = False) -> dict:
    """A whole successful run folder (CSV, summary, marker), nothing else beside it."""
    path = Path(path)
    s = summary(path)
    assert s["status"] == "success", s["status"]
    first = (path / "results.csv").read_text().split("\n", 1)[0]
    assert first.startswith("time,event,"), first
    assert (path / ".vbfmu-result").is_file()
    assert_no_debris(path.parent, path.name)
    if plots:
        assert list(path.glob("*.png"))
    return s


def partial_run(path: Path) -> dict:
    """A whole partial run folder: flagged in the CSV's first line and the summary, no
    plots (nothing of an earlier run mixed in)."""
    path = Path(path)
    s = summary(path)
    assert s["status"] == "partial", s["status"]
    first = (path / "results.csv").read_text().split("\n", 1)[0]
    assert first.startswith("# status: partial"), first
    assert not list(path.glob("*.png")) and not list(path.glob("*.gif"))
    assert sorted(p.name for p in path.iterdir()) == [".vbfmu-result", "results.csv",
                                                      "summary.json"]
    assert_no_debris(path.parent, path.name)
    return s
