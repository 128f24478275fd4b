"""The gate of `make bench-compare` on synthetic pytest-benchmark runs."""

import json

import numpy as np
import pytest

from mgmpc.report.bench.regression import main


def run_file(path, benchmarks: dict[str, tuple[list[float], list[float]]]):
    data = {
        "benchmarks": [
            {"fullname": name, "extra_info": {"round_s": r, "calibration_s": c}}
            for name, (r, c) in benchmarks.items()
        ]
    }
    path.write_text(json.dumps(data))
    return path


ROUNDS = [0.010, 0.011, 0.012, 0.010, 0.013]
CAL = [0.0030, 0.0032, 0.0035, 0.0030, 0.0038]


def base(tmp_path):
    return run_file(tmp_path / "base.json", {"a": (ROUNDS, CAL), "b": (ROUNDS, CAL)})


def test_unchanged_passes_even_when_the_machine_runs_slower(tmp_path, capsys):
    slow = 1.4  # the whole machine 40 % slower: rounds and calibrations alike
    new = run_file(
        tmp_path / "new.json",
        {k: ([slow * t for t in ROUNDS], [slow * c for c in CAL]) for k in ("a", "b")},
    )
    assert main([str(new), "--baseline", str(base(tmp_path))]) == 0
    assert "0 slower by more than 10 % in both" in capsys.readouterr().out


def test_a_slow_calibration_alone_is_not_a_regression(tmp_path):
    # the baseline's calibration was caught by interference that spared the benchmark
    new = run_file(tmp_path / "new.json", {"a": (ROUNDS, [c / 1.3 for c in CAL])})
    assert main([str(new), "--baseline", str(base(tmp_path))]) == 0


def test_a_real_regression_fails_and_is_named(tmp_path, capsys):
    new = run_file(
        tmp_path / "new.json",
        {"a": ([1.2 * t for t in ROUNDS], CAL), "b": (ROUNDS, CAL), "c": (ROUNDS, CAL)},
    )
    flagged = tmp_path / "flagged.txt"
    assert main([str(new), "--baseline", str(base(tmp_path)), "--flagged", str(flagged)]) == 1
    assert flagged.read_text() == "a\n"
    out = capsys.readouterr().out
    assert "1 slower by more than 10 % in both" in out and "new, not in the baseline: c" in out
    line = next(line for line in out.splitlines() if line.strip().startswith("a "))
    assert [float(v) for v in line.split()[1:]] == pytest.approx([20.0, 20.0], abs=0.1)


def test_faster_is_not_a_regression(tmp_path):
    new = run_file(tmp_path / "new.json", {"a": ([0.5 * t for t in ROUNDS], CAL)})
    assert main([str(new), "--baseline", str(base(tmp_path))]) == 0


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "cannot read"),
        ("{not json", "not a JSON file"),
        ('{"x": 1}', "not a pytest-benchmark run"),
        ('{"benchmarks": [{"fullname": "a", "extra_info": {}}]}', "has no calibrated rounds"),
    ],
)
def test_bad_run_files_give_one_line(tmp_path, capsys, content, message):
    new = tmp_path / "new.json"
    if content is not None:
        new.write_text(content)
    assert main([str(new), "--baseline", str(base(tmp_path))]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("mgmpc.report.bench.regression: error: ") and message in err
    assert "\n" not in err


def test_medians_are_of_the_per_round_ratio_and_of_the_rounds(tmp_path):
    from mgmpc.report.bench.regression import medians

    p = run_file(tmp_path / "r.json", {"a": (ROUNDS, CAL)})
    assert medians(p)["a"] == pytest.approx((np.median(np.divide(ROUNDS, CAL)), np.median(ROUNDS)))


def test_baseline_benchmarks_the_gate_does_not_run_need_no_calibration(tmp_path, capsys):
    # `make bench` records every benchmarks/ file, the uncalibrated ones (fmincon candidates,
    # peers) too; `make bench-compare` runs only the calibrated gate against it
    baseline = tmp_path / "latest.json"
    data = json.loads(base(tmp_path).read_text())
    data["benchmarks"].append({"fullname": "fmincon", "extra_info": {}})
    baseline.write_text(json.dumps(data))
    new = run_file(tmp_path / "new.json", {"a": (ROUNDS, CAL), "b": (ROUNDS, CAL)})
    assert main([str(new), "--baseline", str(baseline)]) == 0
    assert "1 benchmarks of the baseline not in this run (not compared)" in capsys.readouterr().out
    data["benchmarks"][0]["extra_info"] = {}  # one the gate compares: still refused
    baseline.write_text(json.dumps(data))
    assert main([str(new), "--baseline", str(baseline)]) == 2
    assert "benchmark a has no calibrated rounds" in capsys.readouterr().err
