"""Getting LLVM's best vector code for this CPU from inside the plugin.

Two settings turn the lane kernel (:mod:`lfd_numba._lanes`) from scalar code
into one 512-bit vector instruction per DTW cell and 8 dimensions:

- LLVM's SLP vectoriser, which numba switches off by default (numba issue
  #8705). ``numba.config.SLP_VECTORIZE`` is read each time a pass manager is
  built, so :func:`vectorising_compiler` switches it on only while *our*
  kernels compile, whether or not the user imported numba before lfd.
- 512-bit vectors. LLVM targets many AVX-512 CPUs with "prefer 256-bit
  vectors". ``NUMBA_CPU_FEATURES=...,-prefer-256-bit`` would change that for
  the whole process and only before numba builds its target machine; instead
  :func:`prefer_wide_vectors` puts LLVM's per-function attribute
  ``"prefer-vector-width"="512"`` on the kernel function, unless the features
  numba compiles for (``llvmlite.binding.get_host_cpu_features()`` unless the
  user set ``NUMBA_CPU_FEATURES``) switch AVX-512 off (``-avx512f``, as on every
  AVX2-only CPU: the AMD Zen 1-3 EPYCs, Intel before Skylake-SP). The attribute
  only states a preference: LLVM never emits a vector wider than the target
  has, so where the features leave AVX-512 to the CPU model (e.g.
  ``NUMBA_CPU_NAME=znver3 NUMBA_CPU_FEATURES=""``) it is set and harmless. On
  AVX2 the 8 lanes are two 256-bit vectors, the widest the CPU has.

Cached kernels (``cache=True``) are keyed by numba on the CPU name and feature
string, so another CPU or another ``NUMBA_CPU_FEATURES`` compiles (and caches)
its own copy instead of loading a wrong one.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import llvmlite.binding as llvm
from numba.core import config, types
from numba.extending import intrinsic

from lfd_numba._selfcheck import Check, trust

WIDE_VECTORS = True
"""Whether :func:`prefer_wide_vectors` asks for 512-bit vectors; the benchmark
switches it off for uncached copies of the kernels to measure the difference."""

SLP = True
"""Whether :func:`vectorising_compiler` enables the SLP vectoriser (benchmark switch)."""


def target_features(context=None) -> str:
    """The LLVM feature string numba compiles for (``"+avx2,+avx512f,..."``)."""
    features = getattr(context.codegen(), "_tm_features", None) if context is not None else None
    if features is None:  # numba's own rule, in case its private attribute moves
        # numba.core.config sets its NUMBA_* attributes at run time: mypy cannot see them
        cpu_features = config.CPU_FEATURES  # type: ignore[attr-defined]
        features = cpu_features if cpu_features is not None else llvm.get_host_cpu_features().flatten()
    return features


def has_avx512(features: str) -> bool:
    """Whether a feature string lets the target use AVX-512: not when it says ``-avx512f``.

    An explicit ``+avx512f`` says yes; a string that does not name it leaves it to
    the CPU model (``NUMBA_CPU_NAME``), which LLVM knows and this function does not.
    """
    return "-avx512f" not in features.split(",")


@intrinsic
def prefer_wide_vectors(typingctx):
    """Mark the calling (compiled) function ``"prefer-vector-width"="512"`` unless AVX-512 is switched off.

    Call it at the top of the function whose code should use 512-bit vectors:
    numba optimises (and vectorises) every ``@njit`` function on its own before
    LLVM inlines it into a caller, so the attribute belongs where the vector
    code is (for a ``prange`` loop that is its body, numba's outlined parallel function).
    """

    def codegen(context, builder, signature, args):
        if WIDE_VECTORS and has_avx512(target_features(context)):
            # llvmlite's attribute set only accepts flag attributes; a key="value"
            # attribute is valid LLVM IR and is written out as-is.
            set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        return context.get_dummy_value()

    return types.none(), codegen


@contextmanager
def vectorising_compiler() -> Iterator[None]:
    """Compile (or load from cache) our kernels with the SLP vectoriser on, then restore the setting."""
    # Apply pending NUMBA_* environment changes now, so that the compiler's own
    # reload_config() finds nothing new and keeps our value.
    config.reload_config()
    # numba.core.config sets its NUMBA_* attributes at run time: mypy cannot see them
    old = config.SLP_VECTORIZE  # type: ignore[attr-defined]
    config.SLP_VECTORIZE = 1 if SLP else 0  # type: ignore[attr-defined]
    try:
        yield
    finally:
        config.SLP_VECTORIZE = old  # type: ignore[attr-defined]


_LOCK = threading.Lock()
_READY: set[Any] = set()


def call(kernel: Callable[..., Any], *args: Any, check: Check | None = None) -> Any:
    """Call a cached kernel; its first call (compilation or cache load) runs with the SLP vectoriser on.

    The first call holds a lock, so that another thread's first call cannot
    restore numba's setting while this one compiles (the setting is global and
    not part of numba's cache key: a kernel compiled without it would stay slow
    on disk). The stage always passes the same argument types, so each kernel
    has one signature and compiles at most once per process.

    ``check`` (:mod:`lfd_numba._selfcheck`) makes that first call on a tiny case
    against the exact reference, and recompiles a wrong kernel from the cache,
    before ``args`` are computed.
    """
    if kernel not in _READY:
        with _LOCK, vectorising_compiler():
            if kernel not in _READY:  # another thread's first call may have finished meanwhile
                if check is None:
                    out = kernel(*args)
                    _READY.add(kernel)
                    return out
                trust(kernel, check)
                _READY.add(kernel)
    return kernel(*args)
