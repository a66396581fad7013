"""Attack ``marine-formation report`` with malformed results.json files: each trial replaces one field of a real run's
results.json (or deletes it) by a value of another type, a payload or an extreme number, and redraws the run;
a trial that raises instead of exiting 0 or 2 is a crash (issue 43). Prints the crashes and their count.

    marine-formation benchmark --controllers pd,eso_dsc_robust --scenarios nominal,hard --seconds 4 --seeds 2 \\
        --series --out /tmp/run --quiet
    python experiments/scripts/fuzz_report.py /tmp/run --seed 2 --trials 400      # crashes 0 (this release)
"""

import argparse
import contextlib
import copy
import io
import json
import random
import tempfile
from pathlib import Path

from marine_formation.cli import main

VALUES = [None, True, -1, 0, 1.5, float("nan"), 1e308, "", "<script>alert(1)</script>", [], {}, [1, 2], {"a": 1},
          "x" * 20000, 2**70]


def paths(o, p=()):
    yield p
    if isinstance(o, dict):
        for k, v in o.items():
            yield from paths(v, p + (k,))
    elif isinstance(o, list):
        for i, v in enumerate(o[:3]):
            yield from paths(v, p + (i,))


def run(folder: Path, seed: int, trials: int) -> int:
    doc = json.loads((folder / "results.json").read_text())
    every = [p for p in paths(doc) if p]
    rng = random.Random(seed)
    crashes = 0
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(trials):
            d = copy.deepcopy(doc)
            p = rng.choice(every)
            o = d
            for k in p[:-1]:
                o = o[k]
            if rng.random() < 0.2 and isinstance(o, dict):
                del o[p[-1]]
            else:
                o[p[-1]] = rng.choice(VALUES)
            (Path(tmp) / "results.json").write_text(json.dumps(d))
            try:
                with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
                    code = main(["report", tmp, "--out", str(Path(tmp) / "out")])
            except Exception as exc:  # noqa: BLE001 - a crash is what this looks for
                crashes += 1
                print("CRASH", p, type(exc).__name__, str(exc)[:150])
                continue
            assert code in (0, 2), code
    print("crashes", crashes)
    return crashes


if __name__ == "__main__":
    a = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    a.add_argument("folder", type=Path)
    a.add_argument("--seed", type=int, default=0)
    a.add_argument("--trials", type=int, default=200)
    args = a.parse_args()
    run(args.folder, args.seed, args.trials)
