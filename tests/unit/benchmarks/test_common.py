"""A benchmark line: the median of paired, interleaved repeats, their spread, and noisy=1."""

from benchmarks import common


def test_the_line_is_the_median_of_paired_ratios_with_its_spread(capsys):
    line = common.report("x", [1.0, 2.0, 1.1, 1.0, 1.2], [2.0, 2.0, 2.2, 2.1, 2.4], "ms",
                         higher_is_better=False)
    fields = dict(kv.split("=") for kv in line.split()[1:])
    assert fields["ratio"] == "2.000" and fields["min"] == "1.000" and fields["max"] == "2.100"
    assert fields["ours"] == "1.1" and fields["baseline"] == "2.1" and fields["repeats"] == "5"
    assert "noisy" in fields  # 2.1 / 1.0 > 1.5
    assert capsys.readouterr().out.strip() == line


def test_a_steady_line_is_not_noisy_and_rates_divide_the_other_way():
    line = common.report("y", [300.0, 310.0, 290.0], [600.0, 600.0, 580.0], "steps/s",
                         higher_is_better=True)
    fields = dict(kv.split("=") for kv in line.split()[1:])
    assert fields["ratio"] == "0.500" and "noisy" not in fields


def test_repeats_alternate_ours_and_the_baseline():
    calls = []
    a, b = common.interleaved(lambda: calls.append("a") or 1.0,
                              lambda: calls.append("b") or 2.0, repeats=3)
    assert calls == ["a", "b"] * 3 and a == [1.0] * 3 and b == [2.0] * 3
