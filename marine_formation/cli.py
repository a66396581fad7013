"""Command line: ``marine-formation reproduce --out DIR``, ``marine-formation benchmark`` and
``marine-formation bench``."""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="marine-formation", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="run the paper's simulations, write figures and a metrics table")
    rep.add_argument("--out", default="results", help="output folder (default: results)")
    rep.add_argument("--gains", default="default", choices=["default", "paper"], help="controller gain preset")
    rep.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    bench = sub.add_parser("bench", help="print throughput figures")
    bench.add_argument("--quick", action="store_true", help="shorter timings (noisier)")
    bench.add_argument("--skip-peers", action="store_true", help="do not time PettingZoo MPE")
    from .benchmark import add_arguments

    add_arguments(sub.add_parser("benchmark", help="controllers x scenarios x seeds with confidence intervals"))
    args = parser.parse_args(argv)
    if args.command == "benchmark":
        from .benchmark import main as benchmark

        benchmark(args, None if argv is None else argv[1:])
        return 0
    if args.command == "reproduce":
        from .reproduce import reproduce

        res = reproduce(args.out, gains=args.gains, progress=not args.no_progress)
        print((res["tables"][1]).read_text())
        print(f"wrote {len(res['figures'])} figures and {', '.join(str(p) for p in res['tables'])} "
              f"in {res['seconds']:.1f} s")
        return 0
    from .bench import run_all

    run_all(quick=args.quick, peers=not args.skip_peers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
