"""The throughput benchmark's plumbing (its numbers are printed, never asserted): the targets table reads the
results it is given, and the MPE peer is the newest simple_spread that mpe2 ships."""

import importlib.util

import pytest

from marine_formation import bench


def test_the_targets_table_reports_each_target_from_the_results(capsys):
    results = {"compile": {"cold": {"import": 0.5, "force": 12.0, "residual": 7.0}}, "mpe": 2000.0,
               "parallel_force": 25_000.0, "parallel_residual": 15_000.0, "vector_1024": 400.0, "paper_rtf": 30_000.0}
    bench.print_targets(results)
    out = capsys.readouterr().out
    assert "12.5 s | MISSED" in out  # import + the first variant
    assert "at most 7.0 s | met" in out
    assert "12.5x | met" in out and "7.5x | MISSED" in out
    assert "1.23M | MISSED" in out


@pytest.mark.skipif(importlib.util.find_spec("mpe2") is None, reason="mpe2 (the bench extra) not installed")
def test_the_mpe_peer_is_the_newest_simple_spread():
    import pkgutil

    import mpe2

    module, name = bench.mpe_module()
    versions = [int(m.name.rsplit("_v", 1)[1]) for m in pkgutil.iter_modules(mpe2.__path__)
                if m.name.startswith("simple_spread_v")]
    assert module.__name__ == f"mpe2.simple_spread_v{max(versions)}" and name.endswith(f"simple_spread_v{max(versions)}")
