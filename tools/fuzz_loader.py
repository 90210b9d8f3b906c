"""Fuzz the experiment loader (by hand, not in CI): ``python tools/fuzz_loader.py [N]``.

N (default 10^4) inputs, half mutations of the seed experiment (values, keys, lines,
indentation, garbage; tests/test_experiment_properties.py:mutated), half random text and
bytes, each parsed, validated and built into a scenario with the output-size checks. The
only allowed failure is a one-line ConfigError; anything else is printed with its input and
the run exits 1. Prints the counts and the most frequent messages.
"""

from __future__ import annotations

import collections
import string
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from test_experiment_properties import _load_and_build, mutated  # noqa: E402

from vbfmu.errors import ConfigError  # noqa: E402


def main(n: int) -> int:
    counts: collections.Counter = collections.Counter()
    messages: collections.Counter = collections.Counter()
    defects = []
    inputs = st.one_of(mutated(), st.text(max_size=400),
                       st.binary(max_size=400).map(lambda b: b.decode("utf-8", "replace")),
                       st.text(string.printable, max_size=400))

    @settings(max_examples=n, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(inputs)
    def one(text):
        counts["inputs"] += 1
        try:
            _load_and_build(text)
            counts["valid"] += 1
        except ConfigError as exc:
            msg = str(exc)
            if "\n" in msg:
                defects.append((text, f"multi-line message: {msg!r}"))
            counts["config_error"] += 1
            messages[msg.split(": ", 2)[-1][:60]] += 1
        except Exception as exc:  # noqa: BLE001 - what the fuzzer looks for
            counts["defect"] += 1
            defects.append((text, f"{type(exc).__name__}: {exc}"))

    t0 = time.perf_counter()
    one()
    wall = time.perf_counter() - t0
    print(f"{counts['inputs']} inputs in {wall:.1f} s: {counts['valid']} valid experiments, "
          f"{counts['config_error']} one-line ConfigErrors, {counts['defect']} defects")
    for msg, k in messages.most_common(12):
        print(f"  {k:6d}  {msg}")
    for text, what in defects[:20]:
        print(f"DEFECT {what}\n  input: {text!r}")
    return 1 if defects else 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000))
