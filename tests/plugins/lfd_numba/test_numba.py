"""The numba backend: exactness of the lane kernel, bounded-memory paths, codegen and the disk cache."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import lfd
from lfd.errors import StageUnavailableError
from lfd.maths import dtw as ref
from tests.conftest import REPO


def walks(seed: int, lengths, n_dims: int = 7) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [np.cumsum(rng.normal(size=(int(k), n_dims)), axis=0) for k in lengths]


def run_logged(code: str, **env: str) -> tuple[dict, str]:
    """Run ``code`` in a fresh interpreter (cwd = repository): the JSON it prints last, and its stderr."""
    import os

    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300, env={**os.environ, **env}
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr


def run_python(code: str, **env: str) -> dict:
    """Run ``code`` in a fresh interpreter (cwd = repository) and return the JSON it prints last."""
    return run_logged(code, **env)[0]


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
    """Code for a fresh process: results, then how many kernels came from the disk cache; warnings to stderr."""
    return (
        "import json, logging, numpy as np, lfd\n"
        "logging.basicConfig(format='%(levelname)s %(name)s: %(message)s')\n"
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
        np.testing.assert_allclose(
            np.array(D), ref.pairwise_block(s, s, cost), rtol=1e-12, atol=1e-12, err_msg=f"cost={cost}"
        )
        if p is not None:
            assert ref.path_cost(s[0], s[1], np.array(p), cost) == pytest.approx(
                ref.optimal_cost(s[0], s[1], cost), rel=1e-12
            ), f"cost={cost}"


@pytest.mark.slow
def test_second_process_loads_every_kernel_from_the_cache(tmp_path):
    """Issue 19's three processes on one empty cache: squared; squared then absolute; all four loaded, all exact.

    Before the fix the third process's absolute distances were the squared kernel's sums (87 % off): both
    costs' pair functions were closures of one factory, one symbol name for two functions. The self-check
    would now repair that with a warning and a recompilation; here neither may happen.
    """
    cache = {"NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")}
    counts = []
    for costs in (("squared",), ("squared", "absolute"), ("squared", "absolute")):
        report, stderr = run_logged(kernel_stats(costs), **cache)
        _check_results(report)
        assert "lfd.numba" not in stderr, stderr
        counts.append((report["hits"], report["misses"]))
    assert counts == [(0, 2), (2, 2), (4, 0)]  # (loaded, compiled): every kernel compiled once, then loaded


def cache_files(cache: Path, kernel) -> list[Path]:
    """The index (.nbi) and data (.nbc) files of ``kernel`` in numba's cache folder ``cache``."""
    return sorted(cache.rglob(f"{kernel.py_func.__module__.rsplit('.', 1)[-1]}.{kernel.__name__}-*"))


@pytest.mark.slow
def test_a_wrong_cached_kernel_is_recompiled_with_a_warning(tmp_path):
    """The squared kernels' cache files copied over the absolute ones' (as the bug did): found, fixed, said.

    numba accepts the copies (same source stamp, same bytecode hash: the two entry points differ only in a
    global's name), so without the self-check ``cost=absolute`` would return squared sums.
    """
    from lfd_numba import _lanes, _path

    cache = tmp_path / "numba-cache"
    env = {"NUMBA_CACHE_DIR": str(cache)}
    run_python(kernel_stats(costs=("squared",)), **env)
    for squared, absolute in ((_lanes.pairs_squared, _lanes.pairs_absolute), (_path.path_squared, _path.path_absolute)):
        files = cache_files(cache, squared)
        assert [f.suffix for f in files] == [".nbc", ".nbi"], files
        stem = f"{squared.__name__}-{squared.py_func.__code__.co_firstlineno}."
        for f in files:
            assert stem in f.name, (stem, f.name)  # numba's naming: <module>.<qualname>-<first line>.py<version>
            shutil.copyfile(
                f, f.with_name(f.name.replace(stem, f"{absolute.__name__}-{absolute.py_func.__code__.co_firstlineno}."))
            )

    report, stderr = run_logged(kernel_stats(costs=("absolute",)), **env)
    _check_results(report)
    for kernel, error in (
        ("pairs_absolute", r"dimension \d of a 6 x 5 pair summed to [\d.e+-]+, the exact DTW to [\d.e+-]+"),
        (
            "path_absolute",
            r"the 6 x 5 path had \d+ steps and cost [\d.e+-]+, the exact DTW path \d+ steps and [\d.e+-]+",
        ),
    ):
        assert re.search(
            rf"WARNING lfd\.numba: numba's disk cache in {re.escape(str(cache))}\S* gave a wrong {kernel} kernel "
            rf"\({error}\): compiling it afresh, which replaces its cache entry",
            stderr,
        ), stderr
    report, stderr = run_logged(kernel_stats(costs=("absolute",)), **env)  # the recompiled entries replaced them
    _check_results(report)
    assert "lfd.numba" not in stderr, stderr
    assert (report["hits"], report["misses"]) == (2, 0)


class FakeKernel:
    """Stands in for a numba dispatcher in the unit tests of :func:`lfd_numba._selfcheck.trust`."""

    __name__ = "pairs_absolute"

    def __init__(self, from_cache: bool, heals: bool) -> None:
        self.stats = types.SimpleNamespace(cache_hits={"sig": int(from_cache)}, cache_path="/cache/lfd_numba")
        self.heals, self.recompiled = heals, 0

    def recompile(self) -> None:
        self.recompiled += 1

    def check(self, kernel) -> str | None:
        return None if kernel.recompiled and kernel.heals else "dimension 3 was 19.7, the exact DTW 8.53"


def test_a_cached_kernel_that_recompiling_fixes_is_used_after_a_warning(caplog):
    from lfd_numba._selfcheck import trust

    kernel = FakeKernel(from_cache=True, heals=True)
    with caplog.at_level("WARNING", logger="lfd.numba"):
        trust(kernel, kernel.check)
    assert kernel.recompiled == 1
    assert re.fullmatch(
        r"numba's disk cache in /cache/lfd_numba gave a wrong pairs_absolute kernel \(dimension 3 was 19\.7, "
        r"the exact DTW 8\.53\): compiling it afresh, which replaces its cache entry \(a few seconds, once\)\. "
        r"A cache copied from another machine or written by another version of lfd_numba does this; "
        r"if it happens again, delete that folder\.",
        "\n".join(r.getMessage() for r in caplog.records if r.name == "lfd.numba"),
    )


@pytest.mark.parametrize(
    ("from_cache", "where"),
    [(True, "loaded from numba's disk cache and compiled afresh"), (False, "compiled afresh")],
)
def test_a_kernel_that_stays_wrong_is_refused(from_cache, where, caplog):
    """Never a silent wrong answer: a kernel wrong even when compiled afresh stops the run with what to do."""
    from lfd_numba._selfcheck import trust

    kernel = FakeKernel(from_cache=from_cache, heals=False)
    refused = pytest.raises(
        StageUnavailableError,
        match=(
            rf"^dtw=numba cannot give exact DTW here: its pairs_absolute kernel, {where}, disagrees with the "
            r"exact DTW on a tiny check case \(dimension 3 was 19\.7, the exact DTW 8\.53\)\. Expected the kernel "
            r"to agree with lfd\.maths\.dtw to 1e-12\. Delete numba's cache folder /cache/lfd_numba \(or point "
            r"NUMBA_CACHE_DIR at an empty folder\) and run again, or use another backend: dtw=dtaidistance\.$"
        ),
    )
    with refused, caplog.at_level("WARNING", logger="lfd.numba"):
        trust(kernel, kernel.check)
    assert kernel.recompiled == int(from_cache)  # a fresh compilation is not repeated
    assert len([r for r in caplog.records if r.name == "lfd.numba"]) == int(from_cache)


def test_the_checks_tell_each_cost_from_the_other():
    """Each check passes its own kernel and fails the other cost's: the bug's wrong kernel is caught."""
    from lfd_numba import _codegen, _lanes, _path
    from lfd_numba._selfcheck import pairs_check, path_check

    for make_check, module, work in ((pairs_check, _lanes, "pairs"), (path_check, _path, "path")):
        for cost, other in (("squared", "absolute"), ("absolute", "squared")):
            kernel = getattr(module, f"{work}_{cost}")
            with _codegen.vectorising_compiler():
                assert make_check(cost)(kernel) is None
                assert make_check(other)(kernel) is not None, (work, cost)


def test_no_kernel_is_a_closure_of_a_factory():
    """numba names compiled code by module, qualified name and a per-process counter, and links cached
    libraries by name: two closures of one factory shared a name across processes (issue 19)."""
    from numba.core.registry import CPUDispatcher

    from lfd_numba import _lanes, _path

    names = [
        f"{module.__name__}.{obj.py_func.__qualname__}"
        for module in (_lanes, _path)
        for obj in vars(module).values()
        if isinstance(obj, CPUDispatcher)
    ]
    assert len(names) >= 8 and len(set(names)) == len(names), names
    assert not [n for n in names if "<locals>" in n]


def test_the_session_numba_cache_is_private():
    """No test writes the package's cache: the session's NUMBA_CACHE_DIR (tests/conftest.py), inherited."""
    import os

    from lfd_numba import _lanes

    session = Path(os.environ["NUMBA_CACHE_DIR"])
    assert not session.resolve().is_relative_to(REPO.resolve())
    assert Path(_lanes.pairs_squared.stats.cache_path).is_relative_to(session)
    code = "import json; from lfd_numba import _path; print(json.dumps(_path.path_squared.stats.cache_path))"
    assert Path(run_python(code)).is_relative_to(session)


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
