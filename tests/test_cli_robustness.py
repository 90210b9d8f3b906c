"""Issue 11: bad input, faults and output locations against every command, as a new user
meets them. Each case asserts the exit status, that stderr is one line naming the file or
key (no traceback), what is on disk afterwards (nothing, a complete result or a flagged
partial one; never a mix) and that nothing is left in TMPDIR.

Runs are in process (:func:`cli_harness.run_inproc`) on short experiments with the
in-process co-simulation backend or the monolithic solver; the signal and concurrency
cases are in ``test_cli_interrupts.py``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from cli_harness import complete_run as complete
from cli_harness import (
    experiment,
    nothing_at,
    one_line,
    partial_run,
    run_inproc,
    summary,
)


@pytest.fixture
def w(tmp_path):
    """A working folder (the user's current directory)."""
    d = tmp_path / "w"
    d.mkdir()
    return d


def _bad(w, argv, rc, *words, out=None):
    """Run, expect ``rc`` and one stderr line with ``words``, nothing written at ``out``
    (default: the run's default result folder), an empty TMPDIR."""
    o = run_inproc(argv, w)
    assert o.rc == rc, (o.rc, o.err)
    one_line(o.err, *words)
    assert o.tmp_left == []
    nothing_at(out if out is not None else w / "results" / "exp")
    return o


# -- YAML that is not what it says --------------------------------------------------------
YAML_CASES = {
    "non-utf8": (b"name: x\xff\n", "line 1", "UTF-8"),
    "duplicate-key": ({"  m: 2500.0": "  m: 2500.0\n  m: 1.0"}, "line", "duplicate key 'm'"),
    "duplicate-section": ({"bridge:": "vehicle:\n  type: rigid_2dof\nbridge:"}, "line",
                          "duplicate key 'vehicle'"),
    "m-true": ({"  m: 2500.0": "  m: true"}, "vehicle.m", "not a Boolean"),
    "m-string": ({"  m: 2500.0": '  m: "2500"'}, "vehicle.m", "without quotes"),
    "gravity-1": ({"  gravity: false": "  gravity: 1"}, "options.gravity", "true or false"),
    "gravity-yes": ({"  gravity: false": '  gravity: "yes"'}, "options.gravity",
                    "true or false"),
    "n_modes-string": ({"  n_modes: 3": '  n_modes: "3"'}, "bridge.n_modes", "without quotes"),
    "n_modes-float": ({"  n_modes: 3": "  n_modes: 3.5"}, "bridge.n_modes", "whole number"),
    "master-step-string": ({"  step: 1.0e-3": '  step: "1e-3"'}, "master.step",
                           "without quotes"),
    "unclosed": ({"  initial: {y1: 0.02,": "  initial: [y1: 0.02,"}, "line", "malformed YAML"),
    "tab-indent": ({"  m: 2500.0": "\tm: 2500.0"}, "line", "malformed YAML"),
    "top-level-list": (b"- vehicle\n- bridge\n", "exp.yaml", "mapping"),
    "empty-file": (b"", "vehicle", "missing"),
    "unknown-key": ({"options:": "optoins:"}, "optoins", "unknown key"),
    "python-tag": ({"  m: 2500.0": "  m: !!python/object:os.system ls"}, "line",
                   "malformed YAML"),
    "nan": ({"  m: 2500.0": "  m: .nan"}, "vehicle.m", "finite"),
    "inf": ({"  EI: 7.0e+8": "  EI: .inf"}, "bridge.EI", "finite"),
    "date": ({"  speed: 18.0": "  speed: 2024-01-01"}, "vehicle.speed", "number"),
    "name-dotdot": ({"name: seed_bridge": "name: ../../x"}, "name", "folder"),
    "name-empty": ({"name: seed_bridge": 'name: ""'}, "name", "empty"),
    "name-slash": ({"name: seed_bridge": "name: a/b"}, "name", "'/'"),
    "name-number": ({"name: seed_bridge": "name: 12"}, "name", "string"),
    "huge-alias-bomb": (b"a: &a [1,1,1,1,1,1,1,1,1,1]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
                        b"c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: &d [*c,*c,*c,*c,*c,*c,*c,"
                        b"*c,*c,*c]\ne: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: [*e,*e,*e,*e,*e,"
                        b"*e,*e,*e,*e,*e]\n", "exp.yaml", "aliases"),
}


@pytest.mark.parametrize("case", sorted(YAML_CASES))
def test_bad_yaml_is_one_line_exit_2_nothing_written(w, case):
    spec, *words = YAML_CASES[case]
    p = experiment(w, raw=spec) if isinstance(spec, bytes) else experiment(w, spec)
    _bad(w, ["run", p], 2, str(p), *words)


def test_numbers_without_a_dot_keep_working(w):
    """PyYAML reads 5e5 as text; the loader reads it as YAML 1.2 does: a number."""
    p = experiment(w, {"  k1: 5.0e+5": "  k1: 5e5", "  k2: 5.0e+5": "  k2: 500000",
                       "  EI: 7.0e+8": "  EI: 7E8"})
    o = run_inproc(["run", p, "--solver", "monolithic", "--quiet", "--no-plots"], w)
    assert o.rc == 0 and o.err == "" and o.tmp_left == []
    s = complete(w / "results" / "seed_bridge")
    assert s["vehicle"]["type"] == "rigid_2dof"


# -- values that pass the schema and then crash, hang or eat memory -----------------------
VALUE_CASES = {
    "speed-1e-6": ({"  speed: 18.0": "  speed: 1.0e-6"}, None, "time.output_dt", "memory"),
    "speed-0.01-cosim": ({"  speed: 18.0": "  speed: 0.01"}, None, "master.step", "h"),
    "I-1e-300": ({"  I: 320.0": "  I: 1.0e-300"}, 0.2, "vehicle", "M"),
    "I-1e-30": ({"  I: 320.0": "  I: 1.0e-30"}, 0.2, "vehicle", "positive definite"),
    "y1-1e300": ({"{y1: 0.02,": "{y1: 1.0e+300,"}, 0.2, "vehicle.initial.y1", "overflow"),
    "x0-500": ({"  x0: 0.0 ": "  x0: 500.0 "}, None, "vehicle.x0", "beyond the span"),
    "t_end-negative": ({}, -1.0, "time.t_end", "> 0"),
    "output_dt-zero": ({"  output_dt: 0.01": "  output_dt: 0"}, None, "time.output_dt", "> 0"),
    "speed-zero": ({"  speed: 18.0": "  speed: 0"}, 0.2, "vehicle.speed", "> 0"),
    "tolerance-key": ({"    bridge.w_mid: 1.0e-3": "    bridge.wmid: 1.0e-3"}, 0.2,
                      "compare.tolerance.bridge.wmid", "matches no result channel"),
    "impulse-outside": ({"compare:": "events:\n  impulse: {I0: 10.0, t: 5.0}\ncompare:"},
                        0.2, "events.impulse", "outside the run"),
}


@pytest.mark.parametrize("case", sorted(VALUE_CASES))
def test_values_that_would_crash_are_refused_up_front(w, case):
    repl, t_end, key, word = VALUE_CASES[case]
    p = experiment(w, repl, t_end=t_end)
    _bad(w, ["run", p, "--quiet"], 2, str(p), key, word, out=w / "results" / "seed_bridge")


def test_a_monolithic_run_of_hours_is_refused_with_the_estimate(w):
    # EI = 1e20: the fastest mode is 6.8e5 rad/s, an explicit method must resolve it
    p = experiment(w, {"  EI: 7.0e+8": "  EI: 1.0e+20"}, t_end=1.0)
    o = run_inproc(["run", p, "--solver", "monolithic"], w, env={"VBFMU_MAX_HOURS": "0.01"})
    assert o.rc == 2 and o.tmp_left == []
    line = one_line(o.err, "monolithic.method", "rad/s", "VBFMU_MAX_HOURS")
    assert "6.76e+05 rad/s" in line
    nothing_at(w / "results" / "seed_bridge")


# -- command-line options -----------------------------------------------------------------
OPTION_CASES = {
    "rtol-negative": (["run", "{p}", "--solver", "monolithic", "--rtol", "-1"], "--rtol",
                      "> 0"),
    "rtol-with-cosim": (["run", "{p}", "--rtol", "1e-6"], "solver", "monolithic only"),
    "solver-choice": (["run", "{p}", "--solver", "euler"], "--solver", "invalid choice"),
    "rtol-not-a-number": (["run", "{p}", "--rtol", "tight"], "--rtol", "invalid float"),
    "unknown-option": (["run", "{p}", "--ouput", "x"], "unrecognized", "--ouput"),
    "compare-step": (["compare", "{p}", "--step", "-1"], "master.step", "> 0"),
    "convergence-one-step": (["convergence", "{p}", "--steps", "1e-3"], "master.step",
                             "two different"),
    "convergence-channel": (["convergence", "{p}", "--steps", "2e-3", "1e-3", "--channels",
                             "bridge.nope"], "bridge.nope", "matches no result channel"),
    "sweep-jobs": (["sweep", "{p}", "--jobs", "0"], "--jobs", ">= 1"),
    "sweep-no-section": (["sweep", "{p}"], "sweep", "section"),
    "modal-no-grid": (["modal", "{p}", "--out", "m"], "frequency_response", ""),
    "derive-model": (["derive", "bicycle"], "model", "invalid choice"),
    "build-bad-yaml": (["build", "{bad}"], "vehicle.m", "> 0"),
    "run-backend-monolithic": (["run", "{p}", "--solver", "monolithic", "--backend",
                                "native"], "solver", "cosim only"),
    "run-ssp-missing": (["run", "nope.ssp"], "nope.ssp", "not found"),
    "export-ssp-bad-yaml": (["export-ssp", "{bad}"], "vehicle.m", "> 0"),
    "study-no-section": (["study", "{p}"], "study", "no 'study' section"),
    "study-bad-yaml": (["study", "{bad}"], "vehicle.m", "> 0"),
    "describe-type": (["describe", "truck9"], "type", "unknown vehicle type"),
    "describe-update-missing": (["describe", "--update", "nope.md"], "--update",
                                "cannot read"),
}


@pytest.mark.parametrize("case", sorted(OPTION_CASES))
def test_bad_options_are_one_line_exit_2(w, case):
    argv, *words = OPTION_CASES[case]
    p = experiment(w)
    bad = experiment(w, {"  m: 2500.0": "  m: -1.0"}, name="bad.yaml")
    argv = [a.format(p=p, bad=bad) for a in argv]
    o = run_inproc(argv, w)
    assert o.rc == 2, (o.rc, o.err)
    one_line(o.err, *words)
    assert o.tmp_left == []
    assert sorted(os.listdir(w)) == [".t", "bad.yaml", "exp.yaml"]  # nothing written


def test_missing_and_folder_experiments(w):
    o = run_inproc(["run", w / "nope.yaml"], w)
    assert o.rc == 2 and one_line(o.err, "nope.yaml", "not found")
    o = run_inproc(["run", w], w)
    assert o.rc == 2 and one_line(o.err, str(w), "is a folder")
    assert sorted(os.listdir(w)) == [".t"]


# -- output locations -----------------------------------------------------------------------
def _commands(p):
    """Every command that writes a result folder, with the option naming it."""
    return {
        "run": ["run", p, "--quiet", "--no-plots"],
        "run-monolithic": ["run", p, "--solver", "monolithic", "--quiet", "--no-plots"],
        "compare": ["compare", p, "--quiet", "--no-plots"],
        "convergence": ["convergence", p, "--steps", "2e-3", "1e-3", "--no-plots"],
        "modal": ["modal", p, "--quiet", "--no-plots"],
        "sweep": ["sweep", p, "--quiet", "--no-plots"],
        "build": ["build", p, "--backend", "pythonfmu"],
        "demo": ["demo", "--no-plots"],
        "study": ["study", p, "--quiet", "--no-plots"],
        "export-ssp": ["export-ssp", p, "--backend", "pythonfmu"],
    }


def _study_experiment(w):
    study = ("study:\n  axes:\n    vehicle.speed: {points: [20.0, 40.0]}\n"
             "  responses: [w_mid]\n  solver: monolithic\n")
    return experiment(w, {"  gravity: false": "  gravity: true"}, t_end=None, append=study,
                      name="st.yaml")


@pytest.mark.parametrize("command", ["run", "run-monolithic", "compare", "convergence",
                                     "modal", "sweep", "build", "demo", "study",
                                     "export-ssp"])
@pytest.mark.parametrize("where", ["file", "under-a-file", "unwritable"])
def test_unusable_output_folder_is_refused_before_any_work(w, command, where):
    p = (HALFCAR if command == "modal" else _sweep_experiment(w) if command == "sweep"
         else _study_experiment(w) if command == "study" else experiment(w))
    f = w / "f"
    f.write_text("x\n")
    target = {"file": f, "under-a-file": f / "sub",
              "unwritable": Path("/sys/vbfmu-test-no-such-folder")}[where]
    if where == "unwritable" and os.access("/sys", os.W_OK) and os.geteuid() != 0:
        pytest.skip("no unwritable folder here")
    argv = [*_commands(p)[command], "--out", target]
    before = sorted(os.listdir(w))
    o = run_inproc(argv, w)
    assert o.rc == 2, (o.rc, o.err)
    one_line(o.err, "--out", str(target))
    assert f.read_text() == "x\n" and o.tmp_left == []
    assert sorted(os.listdir(w)) == sorted({*before, ".t"})


@pytest.mark.parametrize("option", ["--fmu-dir"])
@pytest.mark.parametrize("command", ["compare", "demo"])
def test_fmu_dir_that_is_a_file_is_refused(w, command, option):
    p = experiment(w, backend=None)
    f = w / "f"
    f.write_text("x\n")
    argv = [*_commands(p)[command], "--out", w / "o", option, f]
    o = run_inproc(argv, w)
    assert o.rc == 2, (o.rc, o.err)
    one_line(o.err, option, str(f))
    nothing_at(w / "o")


def test_existing_result_is_kept_unless_overwrite(w):
    p = experiment(w)
    argv = ["run", p, "--solver", "monolithic", "--quiet"]
    assert run_inproc(argv, w).rc == 0
    d = w / "results" / "seed_bridge"
    before = {f.name: f.stat().st_mtime_ns for f in d.iterdir()}
    assert "vehicle.png" in before
    o = run_inproc(argv, w)
    assert o.rc == 2
    one_line(o.err, str(Path("results") / "seed_bridge"), "--overwrite")
    assert {f.name: f.stat().st_mtime_ns for f in d.iterdir()} == before  # as it was
    # --overwrite replaces the folder whole: the old plots go with it
    o = run_inproc([*argv, "--no-plots", "--overwrite"], w)
    assert o.rc == 0 and o.tmp_left == []
    complete(d)
    assert not list(d.glob("*.png"))


def test_overwrite_replaces_only_folders_vbfmu_wrote(w):
    p = experiment(w)
    mine = w / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("keep me\n")
    for extra in ([], ["--overwrite"]):
        o = run_inproc(["run", p, "--quiet", "--out", mine, *extra], w)
        assert o.rc == 2
        one_line(o.err, str(mine), "--out")
        assert sorted(os.listdir(mine)) == ["thesis.tex"]


def test_an_existing_empty_folder_is_used(w):
    p = experiment(w)
    (w / "o").mkdir()
    o = run_inproc(["run", p, "--quiet", "--no-plots", "--out", w / "o"], w)
    assert o.rc == 0 and o.err == "" and o.tmp_left == []
    complete(w / "o")


def test_name_is_the_default_folder(w):
    p = experiment(w, {"name: seed_bridge": "name: my-run_2"})
    assert run_inproc(["run", p, "--quiet", "--no-plots"], w).rc == 0
    complete(w / "results" / "my-run_2")
    # without a name the file name is used, and must itself be usable
    q = experiment(w, {"name: seed_bridge\n": ""}, name=".hidden.yaml")
    o = run_inproc(["run", q, "--quiet"], w)
    assert o.rc == 2 and one_line(o.err, "name", "'.hidden'")


def test_default_folders_of_compare_and_convergence_sit_beside_the_run(w):
    p = experiment(w)
    assert run_inproc(["run", p, "--quiet", "--no-plots"], w).rc == 0
    o = run_inproc(["compare", p, "--quiet", "--no-plots"], w)
    assert o.rc == 0, o.err
    assert (w / "results" / "seed_bridge_compare" / "compare.json").is_file()
    o = run_inproc(["convergence", p, "--steps", "2e-3", "1e-3", "--no-plots"], w)
    assert o.rc == 0, o.err
    assert (w / "results" / "seed_bridge_convergence" / "convergence.json").is_file()
    complete(w / "results" / "seed_bridge")  # untouched by the other two


# -- failed runs ----------------------------------------------------------------------------
def test_failed_run_is_exit_1_with_a_flagged_partial_result(w, monkeypatch):
    import vbfmu.cosim as cosim
    from vbfmu.cosim.faults import FailingSlave

    real = cosim.run_cosim

    def failing(scenario, settings=None, **kw):
        kw["wrap"] = lambda role, s: FailingSlave(s, 0.1) if role == "ground" else s
        return real(scenario, settings, **kw)

    monkeypatch.setattr(cosim, "run_cosim", failing)
    p = experiment(w)
    o = run_inproc(["run", p], w)
    assert o.rc == 1 and o.tmp_left == []
    one_line(o.err, "partial", "fmi2DoStep")
    partial_run(w / "results" / "seed_bridge")


def test_unexpected_exception_is_one_line_exit_1(w, monkeypatch):
    import vbfmu.output

    def boom(*a, **k):
        raise ZeroDivisionError("a defect")

    monkeypatch.setattr(vbfmu.output, "write_run", boom)
    p = experiment(w)
    o = run_inproc(["run", p, "--quiet"], w)
    assert o.rc == 1 and o.tmp_left == []
    one_line(o.err, "internal error", "ZeroDivisionError", "a defect")
    nothing_at(w / "results" / "seed_bridge")


def test_out_of_memory_is_one_line_exit_1(w, monkeypatch):
    import vbfmu.monolithic as mono

    def oom(*a, **k):
        raise MemoryError

    monkeypatch.setattr(mono, "solve_monolithic", oom)
    p = experiment(w)
    o = run_inproc(["run", p, "--solver", "monolithic"], w)
    assert o.rc == 1 and one_line(o.err, "out of memory")
    nothing_at(w / "results" / "seed_bridge")


def test_missing_fmu_is_exit_1_naming_the_file(w, monkeypatch):
    """The rule: FMU problems (missing, damaged, failing) are exit 1; the CLI builds the
    FMUs it needs, so a missing one is not the user's input."""
    import vbfmu.fmu as fmu

    monkeypatch.setattr(fmu, "ensure_fmus", lambda sc, out_dir="fmus", **k: {
        "vehicle": Path(out_dir) / "gone.fmu", "bridge": Path(out_dir) / "gone2.fmu"})
    p = experiment(w, backend=None)
    o = run_inproc(["run", p, "--quiet"], w)
    assert o.rc == 1 and o.tmp_left == []
    one_line(o.err, str(Path("fmus") / "gone.fmu"), "not found")
    nothing_at(w / "results" / "seed_bridge")


# -- every command, once through -------------------------------------------------------------
def test_compare_ok_and_its_folder(w):
    p = experiment(w)
    o = run_inproc(["compare", p, "--quiet", "--out", w / "c"], w)
    assert o.rc == 0, o.err
    assert o.tmp_left == []
    data = json.loads((w / "c" / "compare.json").read_text())
    assert data["passed"] is True and (w / "c" / "compare.png").is_file()
    assert (w / "c" / ".vbfmu-result").is_file()


HALFCAR = Path(__file__).resolve().parents[1] / "experiments" / "halfcar_seed.yaml"


def _sweep_experiment(w):
    sweep = ("sweep:\n  speeds: {points: [20.0, 40.0]}\n  window: on_span\n"
             "  points_per_period: 8\n")
    p = experiment(w, {"  gravity: false": "  gravity: true"}, t_end=None, append=sweep,
                   name="sw.yaml")
    p.write_text(p.read_text().replace("  L: 400.0", "  L: 40.0"))
    return p


def test_sweep_modal_and_derive_run(w):
    p = _sweep_experiment(w)
    o = run_inproc(["sweep", p, "--quiet", "--no-plots", "--out", w / "s"], w)
    assert o.rc == 0, o.err
    assert (w / "s" / "sweep.csv").read_text().count("\n") == 3
    h = HALFCAR
    o = run_inproc(["modal", h, "--quiet", "--no-plots", "--out", w / "m"], w)
    assert o.rc == 0 and (w / "m" / "frf.csv").is_file()
    o = run_inproc(["modal", h, "--quiet", "--no-plots", "--out", w / "m"], w)
    assert o.rc == 2 and one_line(o.err, "--overwrite")
    o = run_inproc(["derive", "halfcar"], w)
    assert o.rc == 0 and "M" in o.out and o.err == ""


def test_demo_checks_every_folder_before_any_work(w):
    (w / "results" / "seed_bridge_impulse").mkdir(parents=True)
    (w / "results" / "seed_bridge_impulse" / "old.csv").write_text("x\n")
    o = run_inproc(["demo", "--no-plots", "--fmu-dir", w / "fmus"], w)
    assert o.rc == 2 and one_line(o.err, "seed_bridge_impulse", "--overwrite")
    assert not (w / "fmus").exists() and not (w / "results" / "seed_bridge").exists()
    o = run_inproc(["demo", "--experiments", w / "none"], w)
    assert o.rc == 2 and one_line(o.err, "seed experiment not found")


def test_summary_of_a_partial_result_says_so(w, monkeypatch):
    """A result flagged partial is flagged everywhere: CSV first line, summary, marker."""
    import vbfmu.cosim as cosim
    from vbfmu.cosim.faults import FailingSlave

    real = cosim.run_cosim
    monkeypatch.setattr(cosim, "run_cosim", lambda sc, st=None, **kw: real(
        sc, st, **{**kw, "wrap": lambda r, s: FailingSlave(s, 0.05) if r == "vehicle" else s}))
    p = experiment(w)
    assert run_inproc(["run", p, "--quiet"], w).rc == 1
    d = w / "results" / "seed_bridge"
    assert summary(d)["partial"] is True
    assert json.loads((d / ".vbfmu-result").read_text())["status"] == "partial"


# -- the Python API gets the same checks (it raises instead of exiting) ---------------------
def test_api_raises_the_same_checks(w):
    import vbfmu
    from vbfmu.errors import ConfigError

    p = experiment(w)
    q = experiment(w, t_end=None, name="q.yaml")
    f = w / "f"
    f.write_text("x\n")
    for call, key in ((lambda: vbfmu.build_fmus(p, f), "out_dir"),
                      (lambda: vbfmu.simulate(q, vehicle__speed=1e-6), "time.output_dt"),
                      (lambda: vbfmu.simulate(p, vehicle__m=True), "vehicle.m"),
                      (lambda: vbfmu.simulate(p, name="../x"), "name"),
                      (lambda: vbfmu.simulate(p, "monolithic", bridge__EI=1e20,
                                              time__t_end=200.0), "monolithic.method")):
        try:
            call()
        except ConfigError as exc:
            assert exc.key == key and "\n" not in str(exc), str(exc)
        else:
            raise AssertionError(f"no ConfigError for {key}")
    assert f.read_text() == "x\n"
