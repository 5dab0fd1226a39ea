"""The instruction-set paths of the march: chosen at run time, forced by PEMTRACK_SIMD, and
giving the same numbers on every path the machine supports."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import pemtrack as pt

SUPPORTED = pt.build_info()["simd_supported"]

_RUN = """
import json, sys, warnings
import numpy as np
warnings.simplefilter("ignore")
import pemtrack as pt
from pemtrack.testing import reduced_case
case = reduced_case(n_freq=8)
outs = ["wheel_rail_force_1", "car_body_acceleration", "rail_acceleration", "slab_acceleration"]
# 20 frequencies, 40 PEM columns on two threads: blocks of 32 and 8 columns on AVX-512, of 16, 16
# and 8 on AVX2 and generic (their PEM blocks are narrower): the numbers must not depend on that
pem = pt.pem(case.replace("analysis.n_freq", 20), outputs=outs, threads=2)
mc = pt.monte_carlo(case, n_samples=40, seed=3, outputs=outs, keep=outs[:1], threads=2)
ballasted = pt.pem(case.replace("track", pt.BallastedTrack(length=40.0)), outputs=outs[:3], threads=2)
np.savez(sys.argv[1], pem=pem.data, mc_sum_sq=mc.sum_sq, kept=mc.kept_samples, ballasted=ballasted.data)
print(json.dumps(pt.build_info()))
"""


def _run_on(path: str, out: str) -> dict:
    env = {**os.environ, "PEMTRACK_SIMD": path}
    done = subprocess.run([sys.executable, "-c", _RUN, out], env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_build_info_names_the_path_the_version_and_the_threads():
    info = pt.build_info()
    assert info["version"] == pt.__version__ and info["core_version"] == pt.__version__
    assert info["simd"] in info["simd_supported"] and "generic" in info["simd_supported"]
    assert info["threads"] >= 1 and info["target"]
    assert info["march_columns"] == {"avx512": 32, "avx2": 24, "generic": 16}[info["simd"]]
    if "PEMTRACK_SIMD" not in os.environ:  # the best path the CPU has
        assert info["simd"] == info["simd_supported"][0]


@pytest.mark.subprocess
def test_every_supported_path_gives_bitwise_the_same_numbers(tmp_path):
    # the paths perform the same operations in the same order (fused multiply-adds on every
    # path): only the width of the instructions, and of AVX2's PEM blocks, differs
    results = {}
    for path in SUPPORTED:
        info = _run_on(path, str(tmp_path / f"{path}.npz"))
        assert info["simd"] == path
        results[path] = np.load(tmp_path / f"{path}.npz")
    first = results[SUPPORTED[0]]
    for path in SUPPORTED[1:]:
        for key in first.files:
            assert np.array_equal(first[key], results[path][key]), (path, key)


@pytest.mark.subprocess
@pytest.mark.parametrize(
    "value, says", [("sse9", "must be one of 'avx512', 'avx2', 'generic'"), ("AVX2", "must be one of")]
)
def test_an_unknown_path_is_refused_when_the_module_loads(value, says):
    env = {**os.environ, "PEMTRACK_SIMD": value}
    done = subprocess.run([sys.executable, "-c", "import pemtrack"], env=env, capture_output=True, text=True)
    assert done.returncode != 0
    assert "PEMTRACK_SIMD" in done.stderr and says in done.stderr


@pytest.mark.subprocess
@pytest.mark.skipif(len(SUPPORTED) < 2, reason="one path on this machine")
def test_the_core_validations_pass_on_every_path():
    # the dense monolithic Newmark reference and the rigid track's frequency-domain solution,
    # run again with each path the machine has besides the default one
    for path in SUPPORTED[1:]:
        env = {**os.environ, "PEMTRACK_SIMD": path}
        files = ["tests/test_dense_reference.py", "tests/test_pem_rigid_track.py", "tests/test_track_kinds.py"]
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-x", *files, "-k", "not extreme"]
        done = subprocess.run(
            cmd, env=env, capture_output=True, text=True, timeout=900, cwd=os.path.dirname(__file__) + "/.."
        )
        assert done.returncode == 0, (path, done.stdout[-3000:])
