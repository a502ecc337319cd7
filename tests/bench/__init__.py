"""lfd's benchmarks (not part of the test run): ``python -m tests.bench``, see README.md."""
