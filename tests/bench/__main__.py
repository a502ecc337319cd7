"""``python -m tests.bench [--quick] [--large] [--out DIR]``: the whole benchmark suite."""

from tests.bench.suite import main

raise SystemExit(main())
