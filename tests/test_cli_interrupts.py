"""Issue 11: real signals sent to a real ``vbfmu`` process at several moments, each case
tried 20 times in a row; and two runs into one folder at once.

Each try asserts the exit status (130 SIGINT, 143 SIGTERM), one stderr line without a
traceback, what is on disk (nothing, or a whole partial result flagged so; an earlier
result untouched unless replaced whole) and an empty TMPDIR (FMU unzip folders
included). The moment comes from the CLI's test markers (``VBFMU_TEST_MARKERS``; with
``VBFMU_TEST_PAUSE`` the process waits there, so the signal lands inside the stage), not
from sleeps. Tries run in forked children of this process (:func:`run_forked`: real
processes, without a second of imports each); the start-up case runs the console script.
"""

from __future__ import annotations

import os
import signal
import time

import pytest
from cli_harness import complete_run as complete
from cli_harness import (
    experiment,
    nothing_at,
    one_line,
    partial_run,
    run_exec,
    run_forked,
    run_inproc,
    spawn_forked,
)

TRIES = 20
INT, TERM = signal.SIGINT, signal.SIGTERM
STATUS = {INT: 130, TERM: 143}


@pytest.fixture
def w(tmp_path):
    d = tmp_path / "w"
    d.mkdir()
    return d


@pytest.fixture
def fmu_work(cli_fmu_work):
    return cli_fmu_work


def _try(argv, cwd, stage, sig, pause=0.1, **kw):
    return run_forked(argv, cwd, stage=stage, sig=sig, pause=f"{stage}:{pause}", **kw)


def _interrupted(o, sig, *words):
    assert o.rc == STATUS[sig], (o.rc, o.err)
    one_line(o.err, f"interrupted by {sig.name}", *words)
    assert o.tmp_left == [], o.tmp_left


@pytest.mark.parametrize("sig", [INT, TERM])
@pytest.mark.parametrize("stage", ["start", "loaded"])
def test_signal_before_the_run_writes_nothing(w, stage, sig):
    p = experiment(w, t_end=0.05)
    for k in range(TRIES):
        out = w / f"o{k}"
        o = _try(["run", p, "--out", out, "--quiet"], w, stage, sig)
        _interrupted(o, sig, "nothing written")
        nothing_at(out)


@pytest.mark.parametrize("sig", [INT, TERM])
def test_signal_while_stepping_writes_a_flagged_partial_result(w, sig):
    p = experiment(w, t_end=0.05)
    for k in range(TRIES):
        out = w / f"o{k}"
        o = _try(["run", p, "--out", out, "--quiet"], w, "stepping", sig)
        _interrupted(o, sig, "partial result written")
        s = partial_run(out)
        assert s["interrupted"] == sig.name and s["n_samples"] >= 1


@pytest.mark.parametrize("sig", [INT, TERM])
def test_signal_on_the_monolithic_solver_writes_a_flagged_partial_result(w, sig):
    p = experiment(w, t_end=0.05)
    for k in range(TRIES):
        out = w / f"o{k}"
        o = _try(["run", p, "--solver", "monolithic", "--out", out, "--quiet"], w,
                 "solving", sig)
        _interrupted(o, sig, "partial result written")
        assert partial_run(out)["interrupted"] == sig.name


def test_signal_mid_monolithic_run_keeps_the_samples_reached(w):
    """No pause: DOP853 on the whole seed crossing (0.6 s), Ctrl-C after 0.2 s."""
    p = experiment(w, t_end=None)
    for k in range(3):
        out = w / f"o{k}"
        o = run_forked(["run", p, "--solver", "monolithic", "--out", out, "--quiet"], w,
                       stage="solving", sig=INT, delay=0.2)
        _interrupted(o, INT, "partial result written")
        s = partial_run(out)
        assert 1 < s["n_samples"] < 2198 and s["t_end"] > 0


def test_signal_while_writing_keeps_the_earlier_result(w):
    p = experiment(w, t_end=0.05)
    out = w / "o"
    assert run_inproc(["run", p, "--out", out, "--quiet", "--no-plots"], w).rc == 0
    before = {f.name: f.read_bytes() for f in out.iterdir()}
    for _ in range(TRIES):
        o = _try(["run", p, "--out", out, "--quiet", "--overwrite"], w, "writing", INT)
        _interrupted(o, INT, "nothing written")
        assert {f.name: f.read_bytes() for f in out.iterdir()} == before
        complete(out)


def test_partial_result_replaces_an_old_one_whole(w):
    """--overwrite and Ctrl-C: the folder holds the partial result, none of the old plots."""
    p = experiment(w, t_end=0.05)
    out = w / "o"
    assert run_inproc(["run", p, "--out", out, "--quiet"], w).rc == 0
    assert list(out.glob("*.png"))
    for _ in range(TRIES):
        o = _try(["run", p, "--out", out, "--quiet", "--overwrite"], w, "stepping", INT)
        _interrupted(o, INT, "partial result written")
        partial_run(out)


@pytest.mark.fmu
@pytest.mark.parametrize("sig", [INT, TERM])
def test_signal_while_fmus_load_leaves_no_unzip_folder(fmu_work, sig):
    """The signal lands between unzipping an FMU and instantiating it (pythonfmu runs
    Python inside fmi2Instantiate: it must not see a KeyboardInterrupt)."""
    d, p = fmu_work
    for k in range(TRIES):
        out = d / f"load-{sig.name}-{k}"
        o = _try(["run", p, "--out", out, "--quiet"], d, "fmu-load", sig)
        _interrupted(o, sig, "nothing written")
        nothing_at(out)
        assert "findClass" not in o.err and "fmi2Instantiate" not in o.err


@pytest.mark.fmu
@pytest.mark.parametrize("sig", [INT, TERM])
def test_signal_while_fmus_step_leaves_a_partial_result_and_no_unzip_folder(fmu_work, sig):
    d, p = fmu_work
    for k in range(TRIES):
        out = d / f"step-{sig.name}-{k}"
        o = _try(["run", p, "--out", out, "--quiet"], d, "stepping", sig)
        _interrupted(o, sig, "partial result written")
        partial_run(out)


def test_signal_on_sweep_and_demo_write_nothing(w):
    from test_cli_robustness import _sweep_experiment

    p = _sweep_experiment(w)
    for k in range(TRIES):
        out = w / f"s{k}"
        o = _try(["sweep", p, "--out", out, "--quiet"], w, "solving", INT)
        _interrupted(o, INT, "nothing written")
        nothing_at(out)
        out = w / f"d{k}"
        o = _try(["demo", "--out", out, "--no-plots"], w, "loaded", TERM)
        _interrupted(o, TERM, "nothing written")
        nothing_at(out)


def test_ctrl_c_at_start_up_is_no_traceback(w):
    """The console script in a new interpreter, Ctrl-C as soon as vbfmu's first line has
    run (the package import, before the imports of the CLI and its commands): exit 130
    and one line, never a traceback. (Earlier, while CPython itself starts, the signal is
    CPython's own: docs/cli.md.)"""
    p = experiment(w, t_end=0.05)
    for k in range(TRIES):
        out = w / f"o{k}"
        o = run_exec(["run", p, "--out", out, "--quiet"], w, stage="import", sig=INT)
        assert o.rc == 130, (o.rc, o.err)
        one_line(o.err, "interrupted by SIGINT", "nothing written")
        nothing_at(out)
        assert o.tmp_left == []


# -- two runs into one folder -----------------------------------------------------------
def test_a_second_run_into_the_same_folder_is_refused(w):
    p = experiment(w, t_end=0.05)
    q = experiment(w, {"  speed: 18.0": "  speed: 20.0"}, t_end=0.05, name="q.yaml")
    for k in range(3):
        out = w / f"o{k}"
        # the first run holds the folder (pausing while it solves), the second comes in
        a = spawn_forked(["run", p, "--solver", "monolithic", "--out", out, "--quiet"], w,
                         pause="solving:0.5")
        assert a.reached("solving")
        b = run_inproc(["run", q, "--solver", "monolithic", "--out", out, "--quiet"], w)
        a = a.wait()
        assert a.rc == 0 and a.err == "", a.err
        assert b.rc == 2 and b.tmp_left == []
        one_line(b.err, str(out), "another vbfmu process", "pid")
        s = complete(out)
        assert s["vehicle"]["speed_m_s"] == 18.0  # the first run's, whole


def test_concurrent_builds_into_one_folder_wait_for_each_other(w):
    """The FMU folder is a cache: a second build waits for the first (a lock per FMU)."""
    from vbfmu.outdir import locked

    target = w / "fmus" / "x.fmu"
    target.parent.mkdir()
    order = []
    import threading

    def second():
        with locked(target):
            order.append("second")

    with locked(target):
        th = threading.Thread(target=second)
        th.start()
        time.sleep(0.1)
        order.append("first")
    th.join()
    assert order == ["first", "second"]
    assert os.listdir(w / "fmus") == []


@pytest.mark.fmu
def test_two_builds_into_one_fmu_folder_both_succeed(cli_fmu_work, tmp_path):
    """Real processes: two ``vbfmu build --force`` into one folder at once; the second
    waits for the first's lock, both end well and the FMUs pass their check."""
    import shutil

    from vbfmu.fmu.verify import verify_fmu

    src, p = cli_fmu_work
    d = tmp_path / "b"
    d.mkdir()
    q = d / p.name
    shutil.copy(p, q)
    a = spawn_forked(["build", q, "--out", d / "fmus", "--force"], d)
    b = spawn_forked(["build", q, "--out", d / "fmus", "--force"], d)
    oa, ob = a.wait(), b.wait()
    assert oa.rc == ob.rc == 0 and oa.err == ob.err == "", (oa.err, ob.err)
    assert oa.tmp_left == ob.tmp_left == []
    fmus = sorted((d / "fmus").glob("*.fmu"))
    assert len(fmus) == 2 and all(verify_fmu(f) is None for f in fmus)
    assert sorted(x.name for x in (d / "fmus").iterdir() if x.name.startswith(".")) == \
        sorted(f".{f.name}.sha256" for f in fmus)  # no lock or temporary file left
