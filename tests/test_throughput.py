"""The throughput benchmark's plumbing (its numbers are printed, never asserted): the targets table reads the
results it is given, and the MPE peer is the newest simple_spread that mpe2 ships."""

from marine_formation import throughput as bench


def test_the_targets_table_reports_each_target_from_the_results(capsys):
    results = {"compile": {"shipped": {"import": 0.5, "force": 4.0, "residual": 3.5}}, "mpe": 2000.0,
               "parallel_force": 25_000.0, "gym_residual": 15_000.0, "vector_1024": 400.0, "paper_rtf": 30_000.0}
    bench.print_targets(results)
    out = capsys.readouterr().out
    assert "4.5 s | met" in out  # import + the first variant
    assert "at most 3.5 s | MISSED" in out
    assert "12.5x | MISSED" in out and "7.5x | MISSED" in out  # 15x and 10x asked
    assert "1.23M | MISSED" in out


def test_the_mpe_peer_is_the_newest_simple_spread(tmp_path, monkeypatch):
    """On a stand-in package laid out as mpe2 is (mpe2 itself is the bench extra, not installed for tests)."""
    package = tmp_path / "fake_mpe"
    package.mkdir()
    for name in ("__init__", "simple_spread_v3", "simple_spread_v10", "simple_spread_v4", "simple_tag_v12"):
        (package / f"{name}.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    module, name = bench.mpe_module("fake_mpe")
    assert module.__name__ == "fake_mpe.simple_spread_v10" and name.endswith("simple_spread_v10")  # 10 > 4, not "4" > "10"
    assert bench.mpe_module("no_such_mpe_package")[0] is None
