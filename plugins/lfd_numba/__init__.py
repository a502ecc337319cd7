"""lfd built-in plugin ``lfd_numba``: the ``numba`` DTW backend (``dtw=numba``), exact and fast.

Registration is cheap: numba is imported only when a distance is first computed.

How it is fast (details in the modules):

- :mod:`lfd_numba._lanes`: the per-dimension distances of a pair in one pass,
  the 7 pose dimensions as the lanes of one 8-wide vector, strips of 4 rows
  to break the dependency chain of the dynamic programme, pairs in parallel
  (``prange``). Same float64 operations as :mod:`lfd.maths.dtw`, so the
  results are identical.
- :mod:`lfd_numba._codegen`: the kernels compile with LLVM's SLP vectoriser
  and, on AVX-512 CPUs, 512-bit vectors (on AVX2 CPUs such as AMD Zen 3: two
  256-bit ones per cell), however the user runs lfd (``python -m lfd``,
  a notebook that imported numba first): both are set per kernel, nothing
  needs an environment variable, and numba's settings for the user's own code
  are left as they were.
- :mod:`lfd_numba._path`: the multi-dimensional warping path keeps 2 bits per
  cell (100 MB for 20000 x 20000 samples instead of a 3.2 GB cost matrix).
- ``cache=True``, one kernel per (work, cost): ``pairs_squared``, ``pairs_absolute``,
  ``path_squared``, ``path_absolute``. Each compiles on its first call only, so a
  run compiles what it uses (a learn run with ``cost=squared``: ``pairs_squared`` and
  ``path_squared``, about 2-3 s and 1 s on 2 cores), and later processes load
  them from ``__pycache__`` (or numba's user cache, or ``NUMBA_CACHE_DIR``) in
  well under a second. numba keys the cache on the CPU
  and ``NUMBA_CPU_FEATURES``, so a changed feature set compiles its own copy.
  numba does not track imported modules: after editing ``_codegen.py``, touch
  ``_lanes.py`` and ``_path.py`` so that their cached kernels are rebuilt.
  Every kernel and helper is a named module-level function (numba links cached
  code by name: two closures of one factory once shared one, issue 19), and
  :mod:`lfd_numba._selfcheck` checks each kernel once per process against the
  exact DTW (under a millisecond), recompiling a wrong cached one with a warning.

Measure it: ``python -m tests.bench.bench_dtw`` (from the repository root);
``python -m tests.bench.bench_numba_cpus`` compares this CPU with an AVX2-only target.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register :class:`lfd_numba.stage.NumbaDTW` as ``dtw=numba``."""
    from lfd_numba.stage import NumbaDTW

    registry.add("dtw", "numba", NumbaDTW)
