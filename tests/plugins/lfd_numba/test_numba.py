"""The numba backend: exactness of the lane kernel, bounded-memory paths, codegen and the disk cache."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import lfd
from lfd.maths import dtw as ref
from tests.conftest import REPO


def walks(seed: int, lengths, n_dims: int = 7) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [np.cumsum(rng.normal(size=(int(k), n_dims)), axis=0) for k in lengths]


def run_python(code: str, **env: str) -> dict:
    """Run ``code`` in a fresh interpreter (cwd = repository) and return the JSON it prints last."""
    import os

    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300, env={**os.environ, **env}
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("n_dims", [1, 8, 9, 16, 17])
@pytest.mark.parametrize("cost", ["squared", "absolute"])
def test_lane_groups_are_exact(n_dims, cost):
    """D > 8 runs in several groups of 8 lanes; results equal the reference to 1e-12."""
    series = walks(n_dims, [13, 8, 21], n_dims)
    D = lfd.create("dtw", "numba", cost=cost).pairwise(series)
    np.testing.assert_allclose(D, ref.pairwise_block(series, series, cost), rtol=1e-12, atol=1e-12)


def test_long_path_is_optimal_against_dtaidistance():
    """A path too long for the Python reference, checked against dtaidistance's optimal C cost."""
    from dtaidistance import dtw as dtai

    a, b = walks(3, [1500, 1300])
    p = lfd.create("dtw", "numba").path(a, b)
    assert ref.is_warping_path(p, len(a), len(b))
    _, distance = dtai.warping_path_fast(a, b, use_ndim=True, include_distance=True)
    assert ref.path_cost(a, b, p) == pytest.approx(distance**2, rel=1e-9)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_path_memory_is_bounded():
    """8000 x 8000 samples: the float64 cost matrix would be 512 MB; the 2-bit directions are 16 MB."""
    code = (
        "import json, numpy as np, lfd\n"
        "def peak(reset=False):  # VmHWM; ru_maxrss would start at the parent's peak\n"
        "    if reset:\n"
        "        open('/proc/self/clear_refs', 'w').write('5')\n"
        "    line = [x for x in open('/proc/self/status') if x.startswith('VmHWM:')][0]\n"
        "    return int(line.split()[1]) / 1024\n"
        "rng = np.random.default_rng(0)\n"
        "a, b = (np.cumsum(rng.normal(size=(8000, 7)), axis=0) for _ in range(2))\n"
        "dtw = lfd.create('dtw', 'numba')\n"
        "dtw.path(a[:20], b[:20])\n"
        "before = peak(reset=True); p = dtw.path(a, b)\n"
        "print(json.dumps({'added_mb': peak() - before, 'length': len(p), 'end': p[-1].tolist()}))\n"
    )
    report = run_python(code)
    assert report["end"] == [7999, 7999] and report["length"] >= 8000
    assert 8 < report["added_mb"] < 64, f"path(8000, 8000) added {report['added_mb']:.0f} MB of peak memory"


def test_numba_config_is_restored_after_use():
    from numba.core import config

    before = config.SLP_VECTORIZE
    lfd.create("dtw", "numba").pairwise(walks(0, [5, 6]))
    assert config.SLP_VECTORIZE == before  # noqa: SIM300 (a numba setting, not a constant)


def test_creating_the_stage_does_not_import_numba():
    code = (
        "import json, sys, lfd\n"
        "dtw = lfd.create('dtw', 'numba'); lfd.create('dtw', 'dtaidistance'); lfd.create('dtw', 'tslearn')\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('numba', 'llvmlite', 'dtaidistance', 'tslearn'))))"
    )
    assert run_python(code) == []


def kernel_stats(costs=("squared", "absolute"), paths: bool = True) -> str:
    """Code for a fresh process: results, then how many kernels came from the disk cache."""
    return (
        "import json, numpy as np, lfd\n"
        "rng = np.random.default_rng(1)\n"
        "s = [rng.normal(size=(n, 7)) for n in (9, 14, 5)]\n"
        "out = {}\n"
        f"for cost in {tuple(costs)!r}:\n"
        "    dtw = lfd.create('dtw', 'numba', cost=cost)\n"
        f"    out[cost] = [dtw.pairwise(s).tolist(), dtw.path(s[0], s[1]).tolist() if {paths} else None]\n"
        "from lfd_numba import _lanes, _path\n"
        "kernels = [_lanes.pairs_squared, _lanes.pairs_absolute, _path.path_squared, _path.path_absolute]\n"
        "out['hits'] = sum(sum(k.stats.cache_hits.values()) for k in kernels)\n"
        "out['misses'] = sum(sum(k.stats.cache_misses.values()) for k in kernels)\n"
        "print(json.dumps(out))\n"
    )


def _check_results(report: dict) -> None:
    rng = np.random.default_rng(1)
    s = [rng.normal(size=(n, 7)) for n in (9, 14, 5)]
    for cost in ("squared", "absolute"):
        if cost not in report:
            continue
        D, p = report[cost]
        np.testing.assert_allclose(np.array(D), ref.pairwise_block(s, s, cost), rtol=1e-12, atol=1e-12)
        if p is not None:
            assert ref.path_cost(s[0], s[1], np.array(p), cost) == pytest.approx(
                ref.optimal_cost(s[0], s[1], cost), rel=1e-12
            )


@pytest.mark.slow
def test_second_process_loads_every_kernel_from_the_cache():
    run_python(kernel_stats())  # fills the cache if this checkout has none yet
    report = run_python(kernel_stats())
    assert report["misses"] == 0 and report["hits"] == 4
    _check_results(report)


def target_flags() -> dict[str, bool]:
    """The features numba compiles for in a fresh process here (``NUMBA_CPU_FEATURES``, else the host's)."""
    from lfd_numba._codegen import target_features

    return {f[1:]: f[0] == "+" for f in target_features().split(",") if f[:1] in "+-" and len(f) > 1}


def narrower_features() -> tuple[str, str]:
    """The target's feature string with its widest vector extension switched off, and that extension's name.

    Switching off what the target lacks would leave the string, and so numba's
    cache key, as it was (the AVX-512 flags on an AVX2-only CPU such as AMD Zen 3).
    A string that names neither extension (``NUMBA_CPU_FEATURES=""``: the CPU
    model's defaults) gets ``-avx2``, which every x86-64 model accepts.
    """
    import llvmlite.binding as llvm

    from lfd_numba._codegen import target_features

    features, flags = target_features(), target_flags()
    if flags.get("avx512f"):
        off = sorted(k for k, on in flags.items() if on and k.startswith(("avx512", "amx", "avx10")))
        name = "AVX-512"
    elif flags.get("avx2"):
        off, name = ["avx2"], "AVX2"
    elif "avx2" not in flags and llvm.get_process_triple().startswith(("x86_64", "i686")):
        return ",".join(f for f in (features, "-avx2") if f), "AVX2 (the CPU model's default)"
    else:
        pytest.skip(f"the target has neither AVX-512 nor AVX2 to switch off (features: {features or 'CPU defaults'})")
    return ",".join(("+" if on and k not in off else "-") + k for k, on in flags.items()), name


@pytest.mark.slow
def test_other_cpu_features_compile_their_own_cache_entry(tmp_path):
    """A changed NUMBA_CPU_FEATURES (the widest vector extension off) must not load code built for other features.

    AVX-512 off where the target has it, else AVX2 off, so that the feature string really changes.
    """
    other_features, switched_off = narrower_features()
    host = {"NUMBA_CACHE_DIR": str(tmp_path)}
    other = {**host, "NUMBA_CPU_FEATURES": other_features}
    code = kernel_stats(costs=("squared",), paths=False)  # one kernel: each compilation costs seconds
    assert run_python(code, **host)["misses"] == 1  # a cache built with the target's features
    first = run_python(code, **other)
    assert first["misses"] == 1 and first["hits"] == 0, f"{switched_off} off loaded the target's kernel"
    _check_results(first)
    again = run_python(code, **other)
    assert again["misses"] == 0 and again["hits"] == 1  # and cached under its own key,
    _check_results(again)
    assert run_python(code, **host)["hits"] == 1  # next to the target's entry


ASM_WIDTHS = (
    "import json, numpy as np\n"
    "from lfd_numba import _codegen, _lanes\n"
    "from lfd_numba.stage import pack_lanes\n"
    "kernel = _lanes.uncached_copy('squared')\n"
    "X, starts, stops = pack_lanes([np.ones((5, 7)), np.zeros((6, 7))])\n"
    "with _codegen.vectorising_compiler():\n"
    "    kernel(X, starts, stops, np.array([0]), np.array([1]), np.empty((1, 8)))\n"
    "asm = '\\n'.join(kernel.inspect_asm().values())\n"
    "print(json.dumps({w: asm.count('vminpd\\t%' + w) + asm.count('vaddpd\\t%' + w) for w in ('zmm', 'ymm')}))\n"
)


@pytest.mark.slow
def test_lane_kernel_uses_512_bit_vectors_where_the_cpu_has_them():
    from numba import njit
    from numba.core import config

    from lfd_numba import _codegen, _lanes
    from lfd_numba.stage import pack_lanes

    if not target_flags().get("avx512f"):
        pytest.skip("the target has no AVX-512 (or leaves it to NUMBA_CPU_NAME): see the 256-bit test")
    # numba already imported and used before the kernel compiles, as in a notebook
    assert njit(lambda x: x + 1)(1) == 2
    before = config.SLP_VECTORIZE
    kernel = _lanes.uncached_copy("squared")  # so that its machine code can be inspected
    X, starts, stops = pack_lanes(walks(0, [5, 6]))
    with _codegen.vectorising_compiler():
        kernel(X, starts, stops, np.array([0]), np.array([1]), np.empty((1, 8)))
    asm = "\n".join(kernel.inspect_asm().values())
    assert "vminpd\t%zmm" in asm and "vaddpd\t%zmm" in asm
    assert config.SLP_VECTORIZE == before  # noqa: SIM300 (a setting): the user's is back for the user's code


@pytest.mark.slow
def test_lane_kernel_uses_256_bit_vectors_on_avx2_targets():
    """An AVX2-only CPU (AMD Zen 1-3, Intel before Skylake-SP): two 256-bit vectors per cell, no 512-bit code.

    On an AVX-512 machine the target is narrowed to AVX2 in a fresh process (NUMBA_CPU_FEATURES).
    """
    flags = target_flags()
    if not flags.get("avx2"):
        pytest.skip("the target has no AVX2 (or leaves it to NUMBA_CPU_NAME)")
    env = {"NUMBA_CPU_FEATURES": narrower_features()[0]} if flags.get("avx512f") else {}
    widths = run_python(ASM_WIDTHS, **env)
    assert widths["zmm"] == 0 and widths["ymm"] >= 8, widths


@pytest.mark.slow
def test_a_learn_run_compiles_only_the_kernels_it_calls(tmp_path):
    """A fresh machine (empty numba cache): ``stage=learn`` with cost=squared compiles 2 of the 4 kernels."""
    import os

    cache = tmp_path / "numba-cache"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "lfd",
            "stage=learn",
            "source=synthetic",
            "figures=false",
            "n_points=100",
            "source.n_recordings=3",
            "source.n_samples=100",
            f"hydra.run.dir={tmp_path / 'run'}",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
        env={**os.environ, "NUMBA_CACHE_DIR": str(cache), "LFD_HOME": str(tmp_path / "home")},
    )
    assert proc.returncode == 0, proc.stderr
    compiled = sorted(p.name.split("-")[0] for p in cache.rglob("*.nbi"))
    assert compiled == ["_lanes.pairs_squared", "_path.path_squared"]
