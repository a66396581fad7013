"""Command line: ``marine-formation reproduce --out DIR``, ``marine-formation benchmark``,
``marine-formation dataset`` and ``marine-formation bench``."""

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
    data = sub.add_parser("dataset", help="an imitation-learning dataset from an in-loop expert (Minari, npz)")
    data.add_argument("--scenario", default="nominal")
    data.add_argument("--controller", default="eso_dsc_robust", help="the expert: eso_dsc_robust, eso_dsc, "
                      "dsc_no_eso or pd")
    data.add_argument("--episodes", type=int, default=100)
    data.add_argument("--seed", type=int, default=0, help="episode k is seeded seed + k")
    data.add_argument("--dataset-id", default=None, help="write a Minari dataset with this id (the datasets extra), "
                      "e.g. marine_formation/nominal-eso_dsc_robust-v0")
    data.add_argument("--npz", default=None, help="write the dataset to this npz file")
    data.add_argument("--decision-dt", type=float, default=0.5)
    data.add_argument("--seconds", type=float, default=600.0, help="episode length [s]")
    data.add_argument("--reference-episodes", type=int, default=100, help="episodes behind each reference score")
    data.add_argument("--envs", type=int, default=64, help="episodes collected at once on the vector env")
    data.add_argument("--action-noise", type=float, default=0.0, help="std of Gaussian noise on the played "
                      "actions (the labels stay the expert's; DART)")
    args = parser.parse_args(argv)
    if args.command == "dataset":
        from .datasets import collect, write_minari, write_npz

        if args.dataset_id is None and args.npz is None:
            parser.error("dataset: give --dataset-id, --npz or both")
        if args.episodes < 1 or args.reference_episodes < 1:
            parser.error("dataset: --episodes and --reference-episodes must be at least 1")
        res = collect(args.scenario, args.controller, args.episodes, args.seed, args.decision_dt, args.seconds,
                      args.reference_episodes, args.envs, args.action_noise)
        meta = res["metadata"]
        print(f"{meta['episodes']} episodes, {meta['transitions']:,} fleet transitions at "
              f"{res['transitions_per_s']:,.0f} per second ({res['transitions_per_s'] * meta['n_vessels']:,.0f} vessel "
              f"transitions/s); reference scores: zero action {meta['ref_min_score']:.1f}, "
              f"{args.controller} {meta['ref_max_score']:.1f} ({meta['reference_episodes']} episodes from seed "
              f"{meta['reference_seed']})")
        if args.npz:
            print(f"wrote {write_npz(args.npz, res['episodes'], meta)}")
        if args.dataset_id:
            dataset = write_minari(args.dataset_id, res["episodes"], meta)
            print(f"wrote Minari dataset {args.dataset_id} ({dataset.total_episodes} episodes, "
                  f"{dataset.total_steps} steps)")
        return 0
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
