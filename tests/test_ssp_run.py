"""``vbfmu run X.ssp``: vbfmu's master on an SSP reproduces the YAML run, also when the
SSD was rewritten as another tool would write it; bad archives fail with one line."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest
from ssp_helpers import SHORT, experiment

pytestmark = pytest.mark.fmu

NAMES = sorted(SHORT)


def _max_rel(a, b) -> dict:
    """Per channel: max |a - b| / peak of b."""
    assert list(a.channels) == list(b.channels)
    np.testing.assert_array_equal(a.time, b.time)
    return {k: float(np.max(np.abs(a[k] - b[k])) / max(np.max(np.abs(b[k])), 1e-300))
            for k in b.channels}


@pytest.mark.parametrize("name", NAMES)
def test_ssp_run_reproduces_the_yaml_run(ssp_exports, fmu_dir, name):
    import vbfmu
    from vbfmu.ssp import run_ssp

    path = ssp_exports.get(name)
    got = run_ssp(path)
    want = vbfmu.simulate(experiment(name), solver="cosim", backend="pythonfmu",
                          fmu_dir=fmu_dir, **SHORT[name])
    assert got.status == want.status == "success"
    assert got.info["ssp_settings"] == "vbfmu annotation"
    errs = _max_rel(got, want)
    assert max(errs.values()) <= 1e-12, errs
    np.testing.assert_array_equal(got.event, want.event)
    assert got.counters == want.counters


def test_ssp_monolithic_solves_the_same_physics(ssp_exports):
    """The scenario rebuilt from the SSP (FMU structures + SSV values) is the
    experiment's: the monolithic solver gives the same result on both."""
    import vbfmu
    from vbfmu.ssp import run_ssp

    name = "seed_bridge_impulse"
    got = run_ssp(ssp_exports.get(name), "monolithic")
    want = vbfmu.simulate(experiment(name), solver="monolithic", **SHORT[name])
    assert got.scenario.impulse == want.scenario.impulse
    assert max(_max_rel(got, want).values()) <= 1e-12


def test_cli_export_and_run(tmp_path, fmu_dir, capsys):
    """The two commands as a user types them: results.csv of the SSP run equals that of
    the YAML run, byte for byte."""
    import yaml

    from vbfmu.cli import main

    data = yaml.safe_load(experiment("seed_bridge").read_text())
    data["time"]["t_end"] = 0.3
    exp = tmp_path / "seed_short.yaml"
    exp.write_text(yaml.safe_dump(data))
    ssp = tmp_path / "seed.ssp"
    assert main(["export-ssp", str(exp), "--out", str(ssp), "--backend", "pythonfmu",
                 "--fmu-dir", str(fmu_dir)]) == 0
    out = capsys.readouterr().out
    assert f"wrote {ssp}" in out and "16 connections" in out  # 8 per contact
    assert main(["run", str(ssp), "--out", str(tmp_path / "a"), "--no-plots",
                 "--quiet"]) == 0
    assert main(["run", str(exp), "--out", str(tmp_path / "b"), "--no-plots",
                 "--quiet", "--backend", "pythonfmu", "--fmu-dir", str(fmu_dir)]) == 0
    a = (tmp_path / "a" / "results.csv").read_bytes()
    assert a == (tmp_path / "b" / "results.csv").read_bytes()


# -- an SSP as another tool would write it ------------------------------------------------
def _copy_ns(el, nsmap):
    """``el`` rebuilt under other namespace prefixes (same namespaces)."""
    from lxml import etree

    new = etree.Element(el.tag, dict(el.attrib), nsmap=nsmap)
    for child in el:
        if isinstance(child.tag, str):
            new.append(_copy_ns(child, nsmap))
    return new


def _foreign(src, dest, keep_annotations: bool):
    """Rewrite the seed SSP: components renamed (car, deck) and reordered, connections
    reversed in order and half of them written input-first, FMUs and parameter sets
    under other paths, the car's parameters moved into an inline system-level binding
    with prefix ``car.``, other namespace prefixes, vbfmu's annotations dropped unless
    ``keep_annotations``."""
    from lxml import etree

    from vbfmu.ssp.xml import NS

    with zipfile.ZipFile(src) as z:
        files = {n: z.read(n) for n in z.namelist()}
    root = etree.fromstring(files.pop("SystemStructure.ssd"))
    rename = {"vehicle": "car", "bridge": "deck"}
    system = root.find("ssd:System", NS)
    elements = system.find("ssd:Elements", NS)
    out_files = {}
    car_params = None
    for c in list(elements):
        new = rename[c.get("name")]
        c.set("name", new)
        fmu = files.pop(c.get("source"))
        c.set("source", f"models/{new}_model.fmu")
        out_files[c.get("source")] = fmu
        b = c.find("ssd:ParameterBindings/ssd:ParameterBinding", NS)
        ssv = files.pop(b.get("source"))
        if new == "car":
            car_params = etree.fromstring(ssv)
            c.remove(c.find("ssd:ParameterBindings", NS))
        else:
            b.set("source", f"params/{new}.ssv")
            out_files[b.get("source")] = ssv
        elements.remove(c)
        elements.insert(0, c)                       # reversed order
    conns = system.find("ssd:Connections", NS)
    links = list(conns)
    for k in links:
        conns.remove(k)
    for i, k in enumerate(reversed(links)):
        s, e = rename[k.get("startElement")], rename[k.get("endElement")]
        sc, ec = k.get("startConnector"), k.get("endConnector")
        if i % 2:
            s, sc, e, ec = e, ec, s, sc               # input first: the same connection
        conns.append(etree.Element(f"{{{NS['ssd']}}}Connection", startElement=s,
                                   startConnector=sc, endElement=e, endConnector=ec))
    pb = etree.Element(f"{{{NS['ssd']}}}ParameterBindings")
    system.insert(0, pb)
    binding = etree.SubElement(pb, f"{{{NS['ssd']}}}ParameterBinding", prefix="car.")
    etree.SubElement(binding, f"{{{NS['ssd']}}}ParameterValues").append(car_params)
    de = root.find("ssd:DefaultExperiment", NS)
    if not keep_annotations:
        de.remove(de.find("ssd:Annotations", NS))
    nsmap = {"a": NS["ssd"], "b": NS["ssc"], "c": NS["ssv"]}
    if keep_annotations:
        nsmap["v"] = "urn:vbfmu:ssp:1"
    ssd = etree.tostring(_copy_ns(root, nsmap), xml_declaration=True, encoding="UTF-8")
    assert (b"urn:vbfmu" in ssd) == keep_annotations
    with zipfile.ZipFile(dest, "w") as z:
        for n, data in {**out_files, "SystemStructure.ssd": ssd}.items():
            z.writestr(n, data)
    return dest


@pytest.mark.parametrize("keep", [True, False], ids=["annotated", "standard-only"])
def test_rewritten_ssp_runs_the_same(ssp_exports, fmu_dir, tmp_path, keep):
    """Standard content alone decides the wiring and the values: the rewritten SSP gives
    the YAML run exactly; without vbfmu's annotation the master uses its documented
    defaults (gauss-seidel, extrapolation 1 with the rates connected, the FMUs' step),
    i.e. the YAML run with master.extrapolation 1."""
    import vbfmu
    from vbfmu.ssp import run_ssp
    from vbfmu.ssp.schema import SSD_SCHEMA, schema_errors

    path = _foreign(ssp_exports.get("seed_bridge"), tmp_path / "foreign.ssp", keep)
    with zipfile.ZipFile(path) as z:
        assert schema_errors(z.read("SystemStructure.ssd"), SSD_SCHEMA) == []
    got = run_ssp(path)
    over = dict(SHORT["seed_bridge"], **({} if keep else {"master__extrapolation": 1}))
    want = vbfmu.simulate(experiment("seed_bridge"), solver="cosim", backend="pythonfmu",
                          fmu_dir=fmu_dir, **over)
    assert got.info["ssp_settings"] == ("vbfmu annotation" if keep else "defaults")
    assert got.info["fmus"] == {"vehicle": "models/car_model.fmu",
                                "bridge": "models/deck_model.fmu"}
    assert max(_max_rel(got, want).values()) <= 1e-12


# -- bad input -------------------------------------------------------------------------------
BRIDGE_FMU = "resources/bridge_clamped-clamped_cosine_n3_nc2.fmu"
SSD = "SystemStructure.ssd"


def _text_edit(member, old, new):
    """An edit of an archive (its members as a dict) replacing ``old`` by ``new`` in the
    text of ``member`` (``new`` None: cut the text in half)."""
    def edit(files):
        text = files[member].decode()
        assert old in text, old
        files[member] = (text[:len(text) // 2] if new is None
                         else text.replace(old, new)).encode()
    return edit


def _drop(member):
    def edit(files):
        del files[member]
    return edit


def _run_fails(path, tmp_path, capsys, *words) -> str:
    from vbfmu.cli import main

    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-plots", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    assert err.startswith(f"vbfmu: error: {path}"), err
    for w in words:
        assert w in err, (w, err)
    assert not out.exists()
    return err


@pytest.mark.parametrize("edit, words", [
    (_drop(BRIDGE_FMU),
     (SSD, "component 'bridge'", BRIDGE_FMU, "not in the archive")),
    (_text_edit(SSD, "</ssd:System>", None), (SSD, "not well-formed")),
    (_text_edit(SSD, ' endConnector="w_1"', ""),
     (SSD, "SSP 1.0 schema", "line ", "endConnector")),
    (_text_edit(SSD, 'endConnector="F_1"', 'endConnector="F_9"'),
     (SSD, "connection vehicle.F_1 -> bridge.F_9", "'F_9' is no variable of component "
      "'bridge'", BRIDGE_FMU)),
    (_text_edit("resources/bridge.ssv", 'name="EI"', 'name="EJ"'),
     ("resources/bridge.ssv", "parameter 'EJ' is no variable of component 'bridge'")),
    (_text_edit(SSD, '<ssd:Connection startElement="vehicle" startConnector="F_2" '
                'endElement="bridge" endConnector="F_2"/>', ""),
     (SSD, "connection vehicle.F_2 -> bridge.F_2 is missing",)),
    (_text_edit(SSD, 'algorithm="gauss-seidel"', 'algorithm="leapfrog"'),
     (SSD, "vbfmu master settings: algorithm", "'leapfrog'")),
], ids=["missing FMU", "malformed SSD", "schema violation", "unknown variable",
        "unknown parameter", "missing connection", "bad master settings"])
def test_bad_ssp_is_one_line_exit_2(ssp_exports, tmp_path, capsys, edit, words):
    with zipfile.ZipFile(ssp_exports.get("seed_bridge")) as z:
        files = {n: z.read(n) for n in z.namelist()}
    edit(files)
    path = tmp_path / "bad.ssp"
    with zipfile.ZipFile(path, "w") as z:
        for n, data in files.items():
            z.writestr(n, data)
    _run_fails(path, tmp_path, capsys, *words)


def test_not_an_archive_and_missing_file(tmp_path, capsys):
    bogus = tmp_path / "bogus.ssp"
    bogus.write_text("not a zip")
    _run_fails(bogus, tmp_path, capsys, "not an SSP archive")
    _run_fails(tmp_path / "absent.ssp", tmp_path, capsys, "file not found")


def test_export_bad_input_leaves_no_file(tmp_path, capsys, monkeypatch):
    from vbfmu.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["export-ssp", str(tmp_path / "nothere.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "nothere.yaml" in err and "not found" in err
    bad = tmp_path / "bad.yaml"
    bad.write_text(experiment("seed_bridge").read_text().replace("EI: 7.0e+8", "EI: -1"))
    assert main(["export-ssp", str(bad), "--out", str(tmp_path / "x.ssp")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "bridge.EI" in err
    assert list(tmp_path.glob("*.ssp")) == [] and list(tmp_path.glob(".*tmp")) == []


def test_archive_written_atomically(tmp_path):
    """A write that fails half way (a member that cannot be read) leaves neither the
    archive nor its temporary file."""
    from pathlib import Path

    from vbfmu.ssp.archive import write_archive

    dest = tmp_path / "x.ssp"
    with pytest.raises(OSError):
        write_archive(dest, {"SystemStructure.ssd": b"<x/>",
                             "resources/a.fmu": Path(tmp_path / "missing.fmu")})
    assert list(tmp_path.iterdir()) == []
