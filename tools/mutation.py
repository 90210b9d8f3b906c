"""Sampled mutation testing of vbfmu/physics, vbfmu/cosim and vbfmu/monolithic (by hand,
not in CI): ``python tools/mutation.py [--budget MIN] [--sample N] [--jobs J] [--seed S]``.

mutmut's approach on a time budget: every mutation site of the three packages is listed
(an arithmetic or comparison operator swapped, a numeric constant changed, a Boolean
flipped, ``and``/``or`` swapped, a unary minus dropped); a random sample (``--seed``) is
applied one at a time to a scratch copy of the repository, and the tests of that package
are run against it (``pytest -x``, with a timeout of 4x their clean run). A mutant is
*killed* when a test fails (or it times out), *survives* when all pass. Writes
``tools/mutation-results.json`` and prints the score and every survivor.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("vbfmu/physics", "vbfmu/cosim", "vbfmu/monolithic")

#: the tests run against a mutant of each package (the ones that exercise it directly)
TESTS = {
    "vbfmu/physics": ["tests/test_basis.py", "tests/test_bridge_basis.py",
                      "tests/test_monolithic_physics.py", "tests/test_fmu_integrators.py",
                      "tests/test_road_profiles.py", "tests/test_vehicle_registry.py",
                      "tests/test_cosim_master.py", "tests/test_vehicles_monolithic.py",
                      "tests/test_mutation_kills.py"],
    "vbfmu/cosim": ["tests/test_cosim_master.py", "tests/test_cosim_faults.py",
                    "tests/test_cosim_extrapolation.py", "tests/test_cosim_grid.py",
                    "tests/test_cosim_commands.py", "tests/test_api.py",
                    "tests/test_cosim_slave_status.py", "tests/test_mutation_kills.py"],
    "vbfmu/monolithic": ["tests/test_monolithic_physics.py", "tests/test_monolithic_run.py",
                         "tests/test_monolithic_seed.py",
                         "tests/test_monolithic_lsoda_events.py",
                         "tests/test_mutation_kills.py"],
}

#: ``--recheck``: the survivors of a run against every test of the area that runs without
#: building FMU files (a wider net than :data:`TESTS`, too slow for every mutant)
WIDE = sorted({*TESTS["vbfmu/physics"], *TESTS["vbfmu/cosim"], *TESTS["vbfmu/monolithic"],
               "tests/test_road_iso8608.py", "tests/test_comfort.py", "tests/test_sweep.py",
               "tests/test_vehicles_extra.py", "tests/test_halfcar_frf.py",
               "tests/test_cosim_faults.py", "tests/test_experiments.py"})

SWAP = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
        ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
        ast.Eq: ast.NotEq, ast.NotEq: ast.Eq, ast.And: ast.Or, ast.Or: ast.And,
        ast.Pow: ast.Mult, ast.FloorDiv: ast.Div, ast.Is: ast.IsNot, ast.IsNot: ast.Is,
        ast.In: ast.NotIn, ast.NotIn: ast.In}


def sites(path: Path) -> list[dict]:
    """Every mutation of one file: ``{"file", "line", "index", "what"}``."""
    tree = ast.parse(path.read_text())
    out = []
    for idx, node in enumerate(ast.walk(tree)):
        line = getattr(node, "lineno", None)
        if line is None:
            continue
        if isinstance(node, (ast.BinOp, ast.BoolOp)) and type(node.op) in SWAP:
            what = f"{type(node.op).__name__} -> {SWAP[type(node.op)].__name__}"
        elif isinstance(node, ast.Compare) and type(node.ops[0]) in SWAP:
            what = f"{type(node.ops[0]).__name__} -> {SWAP[type(node.ops[0])].__name__}"
        elif isinstance(node, ast.Constant) and isinstance(node.value, bool):
            what = f"{node.value} -> {not node.value}"
        elif isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            what = f"{node.value!r} -> {_changed(node.value)!r}"
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            what = "drop unary -"
        else:
            continue
        out.append({"file": str(path.relative_to(REPO)), "line": line, "index": idx,
                    "what": what})
    return out


def _changed(v):
    if v == 0:
        return 1
    if v == 1:
        return 2 if isinstance(v, int) else 1.5
    return v + 1 if isinstance(v, int) else v * 1.5


def mutate(source: str, index: int) -> str:
    """``source`` with the mutation at walk index ``index`` applied (via ast.unparse)."""
    tree = ast.parse(source)
    for idx, node in enumerate(ast.walk(tree)):
        if idx != index:
            continue
        if isinstance(node, (ast.BinOp, ast.BoolOp)):
            node.op = SWAP[type(node.op)]()
        elif isinstance(node, ast.Compare):
            node.ops[0] = SWAP[type(node.ops[0])]()
        elif isinstance(node, ast.Constant) and isinstance(node.value, bool):
            node.value = not node.value
        elif isinstance(node, ast.Constant):
            node.value = _changed(node.value)
        elif isinstance(node, ast.UnaryOp):
            node.op = ast.UAdd()
        break
    return ast.unparse(tree) + "\n"


def scratch(k: int, base: Path) -> Path:
    d = base / f"w{k}"
    if not d.exists():
        ignore = shutil.ignore_patterns(".venv", ".git", "build", "results", "fmus",
                                        "*.egg-info", ".mypy_cache", ".ruff_cache",
                                        ".pytest_cache", ".hypothesis", "__pycache__")
        shutil.copytree(REPO, d, ignore=ignore)
        (d / "fmus").mkdir()
    return d


def run_tests(d: Path, tests: list[str], timeout: float) -> tuple[str, float]:
    t0 = time.perf_counter()
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "MPLBACKEND": "Agg"}
    try:
        p = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                            "-m", "not fmu", *tests], cwd=d, env=env, timeout=timeout,
                           capture_output=True, text=True)
        status = "survived" if p.returncode == 0 else "killed"
    except subprocess.TimeoutExpired:
        status = "killed (timeout)"
    return status, time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--budget", type=float, default=30.0, help="minutes (default 30)")
    ap.add_argument("--sample", type=int, default=200, help="mutants to try at most")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--out", default=str(REPO / "tools" / "mutation-results.json"))
    ap.add_argument("--recheck", metavar="JSON", default=None,
                    help="re-run the survivors of an earlier run against the wider test set "
                         "(WIDE); writes JSON with their new status")
    ap.add_argument("--first", default="", help="--recheck: files (comma-separated parts "
                    "of their paths) whose survivors go first")
    args = ap.parse_args()
    if args.recheck:
        return recheck(args)

    all_sites = [s for pkg in PACKAGES for f in sorted((REPO / pkg).glob("*.py"))
                 for s in sites(f)]
    rng = random.Random(args.seed)
    sample = rng.sample(all_sites, min(args.sample, len(all_sites)))
    base = Path(tempfile.mkdtemp(prefix="vbfmu-mutation-"))
    end = time.monotonic() + 60 * args.budget
    print(f"{len(all_sites)} mutation sites in {', '.join(PACKAGES)}; trying {len(sample)} "
          f"(seed {args.seed}) within {args.budget:g} min, {args.jobs} jobs", flush=True)

    def pkg_of(s):
        return next(p for p in PACKAGES if s["file"].startswith(p))

    clean = {}
    d0 = scratch(0, base)
    for pkg in PACKAGES:
        status, secs = run_tests(d0, TESTS[pkg], 3600)
        if status != "survived":
            print(f"the tests of {pkg} fail without a mutant: fix them first")
            return 2
        clean[pkg] = secs
        print(f"  clean run of the {pkg} tests: {secs:.0f} s", flush=True)

    results = []

    def one(k, s):
        if time.monotonic() > end:
            return None
        d = scratch(k % args.jobs, base)
        f = d / s["file"]
        original = f.read_text()
        try:
            f.write_text(mutate((REPO / s["file"]).read_text(), s["index"]))
            status, secs = run_tests(d, TESTS[pkg_of(s)], 4 * clean[pkg_of(s)] + 30)
        finally:
            f.write_text(original)
        r = {**s, "status": status, "seconds": round(secs, 1)}
        print(f"  {status:16s} {s['file']}:{s['line']} {s['what']}", flush=True)
        return r

    # each job owns one scratch copy: mutants of job j run in w<j> one after the other
    with ThreadPoolExecutor(args.jobs) as pool:
        lanes = [[(k, s) for k, s in enumerate(sample) if k % args.jobs == j]
                 for j in range(args.jobs)]
        futures = [pool.submit(lambda lane: [one(k, s) for k, s in lane], lane)
                   for lane in lanes]
        for fu in futures:
            results += [r for r in fu.result() if r is not None]
    shutil.rmtree(base, ignore_errors=True)
    killed = [r for r in results if r["status"].startswith("killed")]
    survived = [r for r in results if r["status"] == "survived"]
    score = len(killed) / len(results) if results else float("nan")
    summary = {"sites": len(all_sites), "tried": len(results), "killed": len(killed),
               "survived": len(survived), "score": score, "seed": args.seed,
               "budget_min": args.budget, "results": results}
    Path(args.out).write_text(json.dumps(summary, indent=1) + "\n")
    print(f"score {score:.3f}: {len(killed)} killed of {len(results)} tried "
          f"({len(all_sites)} sites)")
    for r in survived:
        print(f"SURVIVED {r['file']}:{r['line']} {r['what']}")
    return 0


def recheck(args) -> int:
    """The survivors of ``args.recheck`` against :data:`WIDE` (the same mutants)."""
    data = json.loads(Path(args.recheck).read_text())
    survivors = [r for r in data["results"] if r["status"] == "survived"]
    first = [f for f in (args.first or "").split(",") if f]
    survivors.sort(key=lambda r: next((i for i, f in enumerate(first) if f in r["file"]),
                                      len(first)))
    base = Path(tempfile.mkdtemp(prefix="vbfmu-mutation-"))
    tests = [t for t in WIDE if (REPO / t).exists()]
    status, clean = run_tests(scratch(0, base), tests, 3600)
    if status != "survived":
        print("the wide test set fails without a mutant: fix it first")
        return 2
    print(f"rechecking {len(survivors)} survivors against {len(tests)} test files "
          f"(clean run {clean:.0f} s)", flush=True)
    end = time.monotonic() + 60 * args.budget
    out = []

    def lane(j):
        d = scratch(j, base)
        for r in survivors[j::args.jobs]:
            if time.monotonic() > end:
                return
            f = d / r["file"]
            original = f.read_text()
            try:
                f.write_text(mutate((REPO / r["file"]).read_text(), r["index"]))
                st, secs = run_tests(d, tests, 4 * clean + 30)
            finally:
                f.write_text(original)
            out.append({**r, "status": st, "seconds": round(secs, 1), "tests": "wide"})
            print(f"  {st:16s} {r['file']}:{r['line']} {r['what']}", flush=True)

    with ThreadPoolExecutor(args.jobs) as pool:
        list(pool.map(lane, range(args.jobs)))
    shutil.rmtree(base, ignore_errors=True)
    killed = sum(r["status"].startswith("killed") for r in out)
    Path(args.out).write_text(json.dumps({"rechecked": len(out), "killed": killed,
                                          "survived": len(out) - killed, "results": out},
                                         indent=1) + "\n")
    print(f"rechecked {len(out)}: {killed} killed by the wider tests, "
          f"{len(out) - killed} still survive")
    for r in out:
        if r["status"] == "survived":
            print(f"SURVIVED {r['file']}:{r['line']} {r['what']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
