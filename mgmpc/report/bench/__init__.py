"""The report of a benchmark run (``make bench``): pytest-benchmark's JSON into reports/bench.md."""
