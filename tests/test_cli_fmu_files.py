"""Issue 11, FMU files: a cached FMU is verified (content hash) before use and rebuilt
when damaged, with one warning line naming the file; an FMU file that cannot be used is
one error line naming the file (exit 1: the rule for every FMU problem, docs/cli.md)."""

from __future__ import annotations

import shutil
import zipfile

import pytest
from cli_harness import complete_run as complete
from cli_harness import one_line, run_inproc

pytestmark = pytest.mark.fmu


@pytest.fixture
def work(cli_fmu_work, tmp_path):
    """A copy of the built FMUs in a folder of this test's own."""
    src, p = cli_fmu_work
    d = tmp_path / "w"
    shutil.copytree(src / "fmus", d / "fmus")
    shutil.copy(p, d / p.name)
    return d, d / p.name


def _one(d, stem):
    """The one FMU file of ``stem`` the build made (``<stem>.fmu`` or, native,
    ``<stem>_native.fmu``: whichever backend the machine's default picked)."""
    (f,) = sorted((d / "fmus").glob(f"{stem}*.fmu"))
    return f


def _flip_inside_a_member(fmu, member_part="binaries"):
    """Change one byte in the compressed data of a member (not the structure file, so
    the cache key read from it is intact)."""
    with zipfile.ZipFile(fmu) as z:
        info = next(i for i in z.infolist() if member_part in i.filename
                    and i.compress_size > 1000)
    data = bytearray(fmu.read_bytes())
    k = info.header_offset + 30 + len(info.filename) + len(info.extra) + info.compress_size // 2
    data[k] ^= 0xFF
    fmu.write_bytes(bytes(data))


def test_a_damaged_cached_fmu_is_rebuilt_and_said_so(work):
    d, p = work
    fmu = _one(d, "vehicle_rigid_2dof")
    _flip_inside_a_member(fmu)
    o = run_inproc(["run", p, "--quiet", "--no-plots"], d)
    assert o.rc == 0 and o.tmp_left == []
    one_line(o.err, "warning", str(fmu.relative_to(d)), "damaged", "rebuilding")
    complete(d / "results" / "seed_bridge")
    o = run_inproc(["run", p, "--quiet", "--no-plots", "--overwrite"], d)
    assert o.rc == 0 and o.err == ""  # the rebuilt FMU passes its check


def test_a_damaged_fmu_without_a_recorded_hash_fails_the_zip_check(work):
    d, p = work
    fmu = _one(d, "vehicle_rigid_2dof")
    (fmu.parent / f".{fmu.name}.sha256").unlink()
    _flip_inside_a_member(fmu)
    o = run_inproc(["build", p, "--out", d / "fmus"], d)
    assert o.rc == 0 and o.tmp_left == []
    one_line(o.err, "warning", fmu.name, "damaged")
    assert "vehicle: " in o.out and "(built)" in o.out and "(up to date)" in o.out


def test_an_fmu_file_that_cannot_be_used_names_the_file_and_the_fix(work, tmp_path):
    from vbfmu.config import load_experiment
    from vbfmu.cosim import live_slaves, run_cosim
    from vbfmu.errors import FmuCallError
    from vbfmu.scenario import build_scenario

    d, p = work
    sc = build_scenario(load_experiment(p))
    bridge = _one(d, "bridge_clamped-clamped_cosine_n3_nc2")
    cut = tmp_path / "cut.fmu"
    cut.write_bytes(_one(d, "vehicle_rigid_2dof").read_bytes()[:5000])
    for vehicle, words in ((cut, ("cut.fmu", "not a valid FMU", "vbfmu build --force")),
                           (tmp_path / "gone.fmu", ("gone.fmu", "not found"))):
        with pytest.raises(FmuCallError) as ei:
            run_cosim(sc, fmus={"vehicle": vehicle, "bridge": bridge})
        msg = str(ei.value)
        assert "\n" not in msg and all(w in msg for w in words), msg
    assert not live_slaves()
