"""Scoring an exported policy (``export:DIR``) beside its base, as the RLlib and TorchRL tests both do."""

from marine_formation.benchmark.run import BenchmarkConfig, run


def base_and_export(export_dir) -> tuple[dict, dict]:
    """The benchmark's records of ``eso_dsc_robust`` and of the export on one nominal seed, 20 s."""
    config = BenchmarkConfig(scenarios=("nominal",), controllers=("eso_dsc_robust", f"export:{export_dir}"),
                             seeds=1, seconds=20.0, trust_policy_files=True)
    base, exported = run(config, quiet=True)["records"]
    return base, exported


def without_name(record: dict) -> dict:
    return {k: v for k, v in record.items() if k != "controller"}
