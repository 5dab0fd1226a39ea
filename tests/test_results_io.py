"""Results files: PEM and Monte Carlo results through NetCDF and back; damaged, edited and foreign
files refused with a ResultFileError; atomic and interruptible writes."""

from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pemtrack as pt
from pemtrack.results_io import FORMAT_VERSION, ResultFileError, variable_name
from pemtrack.testing import reduced_case

netCDF4 = pytest.importorskip("netCDF4")

pytestmark = pytest.mark.filterwarnings("ignore:German")

#: float32 rounding of the stored PSD: at most 2^-24 relative
F32 = 2.0**-24
#: results of a run against the same run by another build of the kernel, relative to the peak
ROUND_OFF = 1e-8


@pytest.fixture(autouse=True, scope="module")
def _short_read_timeout():
    # the files here are small: a forked reader that needs more than 5 s is stuck
    from pemtrack import results_io

    old, results_io.READ_TIMEOUT_S = results_io.READ_TIMEOUT_S, 5.0
    yield
    results_io.READ_TIMEOUT_S = old


@pytest.fixture(scope="module")
def light_case() -> pt.Case:
    return reduced_case(n_freq=4, f_max=20.0)


@pytest.fixture(scope="module")
def pem_result(light_case) -> pt.PemResult:
    return pt.pem(light_case)


@pytest.fixture(scope="module")
def mc_result(light_case) -> pt.MonteCarloResult:
    return pt.monte_carlo(light_case, n_samples=16, seed=7, keep=["wheel_rail_force_1", "rail_acceleration"])


@pytest.fixture(scope="module")
def pem_file(tmp_path_factory, pem_result) -> str:
    path = tmp_path_factory.mktemp("files") / "pem.nc"
    pt.save_result(pem_result, path)
    return str(path)


def _copy(src, tmp_path, name="copy.nc"):
    dst = tmp_path / name
    shutil.copyfile(src, dst)
    return dst


def _same_axes(a, b):
    assert type(a) is type(b)
    assert b.case == a.case
    assert b.outputs == a.outputs
    assert [b.unit(n) for n in b.outputs] == [a.unit(n) for n in a.outputs]
    np.testing.assert_array_equal(b.time, a.time)
    np.testing.assert_array_equal(b.position, a.position)
    assert b.plan.window == a.plan.window
    assert b.wall_time == a.wall_time


def test_pem_result_round_trips_with_the_psd_in_float32(pem_file, pem_result):
    back = pt.load_result(pem_file)
    _same_axes(pem_result, back)
    np.testing.assert_array_equal(back.frequency, pem_result.frequency)
    for name in pem_result.outputs:
        np.testing.assert_allclose(back.psd(name), pem_result.psd(name), rtol=F32, atol=0)
        np.testing.assert_allclose(back.psd(name, per="rad/s"), pem_result.psd(name, per="rad/s"), rtol=2 * F32)
        np.testing.assert_array_equal(back.sd(name), pem_result.sd(name))
    a, b = pem_result.summary(), back.summary()
    assert [r["frequency"] for r in b] == [r["frequency"] for r in a]
    assert [r["mean_sd"] for r in b] == [r["mean_sd"] for r in a]
    assert not back.has_pseudo and "no pseudo response" in repr(back)
    with pytest.raises(ValueError, match="pseudo=True"):
        back.pseudo("rail_acceleration")
    with pytest.raises(ValueError, match="pseudo=True"):
        pt.save_result(back, os.path.dirname(pem_file) + "/again.nc", pseudo=True)


def test_pem_result_with_the_pseudo_response_round_trips_exactly(tmp_path, pem_result):
    pt.save_result(pem_result, tmp_path / "pem.nc", pseudo=True)
    back = pt.load_result(tmp_path / "pem.nc")
    _same_axes(pem_result, back)
    assert back.has_pseudo and back.data.dtype == np.complex128
    np.testing.assert_array_equal(back.data, pem_result.data)
    assert back.summary() == pem_result.summary()


def test_monte_carlo_result_round_trips(tmp_path, mc_result):
    path = tmp_path / "mc.nc"
    pt.save_result(mc_result, path)
    back = pt.load_result(path)
    _same_axes(mc_result, back)
    assert (back.n_samples, back.seed, back.kept) == (16, 7, ("wheel_rail_force_1", "rail_acceleration"))
    for name in ("sum", "sum_sq", "kept_samples", "exceed_steps", "exceed_per_step"):
        a, b = getattr(mc_result, name), getattr(back, name)
        assert b.dtype == a.dtype and b.shape == a.shape, name
        np.testing.assert_array_equal(b, a, err_msg=name)
    assert back.linearity == mc_result.linearity


def test_monte_carlo_without_kept_samples_and_a_large_seed_round_trips(tmp_path, light_case):
    mc = pt.monte_carlo(light_case, n_samples=4, seed=2**64 - 1, outputs=["car_body_acceleration"])
    pt.save_result(mc, tmp_path / "mc.nc")
    back = pt.load_result(tmp_path / "mc.nc")
    assert back.kept == () and back.kept_samples.shape == mc.kept_samples.shape and back.seed == 2**64 - 1
    np.testing.assert_array_equal(back.sd("car_body_acceleration"), mc.sd("car_body_acceleration"))


def test_the_comfort_and_safety_table_is_stored_and_checked(tmp_path, pem_result):
    rows = [{"quantity": "Wz (Sperling), floor @ +8.75 m", "value": 2.24, "unit": "-"},
            {"quantity": "E[max |P1|]", "value": 28835.2, "unit": "N"}]  # fmt: skip
    path = tmp_path / "assessed.nc"
    pt.save_result(pem_result, path, assessment=rows)
    assert pt.load_assessment(path) == rows
    _same_axes(pem_result, pt.load_result(path))
    plain = tmp_path / "plain.nc"
    pt.save_result(pem_result, plain)
    assert pt.load_assessment(plain) == []
    with netCDF4.Dataset(path, "a") as ds:
        ds["assessment_value"][1] = 1.0  # an edited value
    with pytest.raises(ResultFileError, match="checksum"):
        pt.load_assessment(path)
    with pytest.raises(ValueError, match=r"assessment\[0\]\.value: must be finite"):
        pt.save_result(
            pem_result, tmp_path / "bad.nc", assessment=[{"quantity": "q", "value": float("nan"), "unit": "-"}]
        )
    with pytest.raises(TypeError, match=r"assessment\[0\]"):
        pt.save_result(pem_result, tmp_path / "bad.nc", assessment=[{"quantity": "q"}])
    assert not (tmp_path / "bad.nc").exists()


def test_the_file_follows_the_cf_conventions(pem_file, pem_result):
    with netCDF4.Dataset(pem_file) as ds:
        for key in ("title", "source", "history", "date_created", "references", "case_toml"):
            assert ds.getncattr(key), key
        assert ds.Conventions == "CF-1.10" and ds.pemtrack_format == FORMAT_VERSION
        assert ds.source.startswith(f"pemtrack {pt.__version__}")
        assert ds["time"].units == "s" and ds["frequency"].units == "Hz" and ds["position"].units == "m"
        psd = ds[variable_name("psd", "rail_acceleration")]
        assert psd.dimensions == ("time", "frequency") and psd.dtype == np.float32
        assert psd.units == "m2 s-4 Hz-1" and "2^-24" in psd.comment and psd.output == "rail_acceleration"
        assert ds[variable_name("psd", "wheel_rail_force_1")].units == "N2 Hz-1"
        assert ds[variable_name("sd", "car_body_pitch_acceleration")].units == "rad s-2"
        assert "at x = 31.875 m" in ds[variable_name("sd", "rail_acceleration")].long_name
        filters = psd.filters()
        assert filters["zlib"] and filters["shuffle"] and filters["fletcher32"]
        assert list(ds["output"][:]) == pem_result.outputs
        assert ds.getncattr("case.track.rail_pad.stiffness") == 6.0e7
        assert ds.getncattr("case.analysis.n_freq") == 4
    xr = pytest.importorskip("xarray")
    with xr.open_dataset(pem_file) as ds:
        np.testing.assert_array_equal(ds["sd_wheel_rail_force_1"].values, pem_result.sd("wheel_rail_force_1"))


def test_a_further_observation_point_gets_a_cf_variable_name():
    assert variable_name("sd", "rail_acceleration@33.75") == "sd_rail_acceleration_at_33p75"


@pytest.mark.full_track
def test_the_base_case_file_is_a_few_mb():
    res = pt.pem(pt.Case.paper().replace("analysis.n_freq", 50))
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        pt.save_result(res, os.path.join(d, "pem.nc"))
        size = os.path.getsize(os.path.join(d, "pem.nc"))
    # 23 outputs x 1396 times x 50 frequencies: 6.4 MB of float32 PSD before compression
    assert size < 0.75 * 23 * 1396 * 50 * 4


# ----------------------------------------------------------------------------
# refused files: each reproduces a defect of the earlier reader, which took them
# ----------------------------------------------------------------------------


def test_a_foreign_netcdf_file_is_refused(tmp_path):
    path = tmp_path / "other.nc"
    with netCDF4.Dataset(path, "w") as ds:
        ds.createDimension("x", 3)
        ds.createVariable("a", "f8", ("x",))[:] = np.arange(3.0)
    with pytest.raises(ResultFileError, match=r"other\.nc: not a pemtrack result file"):
        pt.load_result(path)


@pytest.mark.parametrize(
    "content, what",
    [
        (b"", "empty"),
        (b"output,unit\nrail,m\n" * 50, r"\d+ bytes"),
        (b"CDF\x01" + b"\0" * 60, "it has no pemtrack_format"),
    ],
)
def test_empty_and_non_netcdf_files_are_refused(tmp_path, content, what):
    path = tmp_path / "x.nc"
    path.write_bytes(content)
    with pytest.raises(ResultFileError, match=rf"x\.nc: not a pemtrack result file \({what}"):
        pt.load_result(path)


def test_missing_files_and_folders(tmp_path, pem_result):
    with pytest.raises(FileNotFoundError, match="no such file"):
        pt.load_result(tmp_path / "none.nc")
    with pytest.raises(IsADirectoryError, match="a folder"):
        pt.load_result(tmp_path)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        pt.save_result(pem_result, tmp_path / "missing" / "pem.nc")


@pytest.mark.parametrize("keep", [0.9, 0.5, 0.1])
def test_a_truncated_file_is_refused(tmp_path, pem_file, keep):
    data = open(pem_file, "rb").read()
    path = tmp_path / "cut.nc"
    path.write_bytes(data[: int(keep * len(data))])
    with pytest.raises(ResultFileError, match=r"cut\.nc: "):
        pt.load_result(path)


def test_4_kb_of_flipped_bytes_are_found(tmp_path, pem_file):
    data = bytearray(open(pem_file, "rb").read())
    start = len(data) // 2
    data[start : start + 4096] = bytes(b ^ 0xFF for b in data[start : start + 4096])
    path = tmp_path / "flipped.nc"
    path.write_bytes(bytes(data))
    with pytest.raises(ResultFileError, match=r"flipped\.nc: (damaged|not a pemtrack)"):
        pt.load_result(path)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_nan_and_inf_arrays_are_refused(tmp_path, pem_file, value):
    path = _copy(pem_file, tmp_path)
    with netCDF4.Dataset(path, "a") as ds:
        v = ds[variable_name("sd", "rail_acceleration")]
        v[3] = value
    with pytest.raises(ResultFileError, match="sd_rail_acceleration holds 1 NaN or infinite"):
        pt.load_result(path)


def test_swapped_output_labels_are_refused(tmp_path, pem_file):
    path = _copy(pem_file, tmp_path)
    with netCDF4.Dataset(path, "a") as ds:
        names = list(ds["output"][:])
        names[0], names[1] = names[1], names[0]
        ds["output"][:] = np.asarray(names, dtype=object)
    with pytest.raises(ResultFileError, match="checksum"):  # the order of the outputs changed
        pt.load_result(path)
    path = _copy(pem_file, tmp_path, "labels.nc")
    with netCDF4.Dataset(path, "a") as ds:
        ds[variable_name("sd", "wheel_rail_force_1")].output = "wheel_rail_force_2"
    with pytest.raises(ResultFileError, match="sd_wheel_rail_force_1 is labelled 'wheel_rail_force_2'"):
        pt.load_result(path)
    path = _copy(pem_file, tmp_path, "renamed.nc")
    with netCDF4.Dataset(path, "a") as ds:  # the data of two outputs swapped, labels and all
        a, b = variable_name("psd", "wheel_rail_force_1"), variable_name("psd", "wheel_rail_force_2")
        ds.renameVariable(a, "tmp")
        ds.renameVariable(b, a)
        ds.renameVariable("tmp", b)
        ds[a].output, ds[b].output = "wheel_rail_force_1", "wheel_rail_force_2"
    with pytest.raises(ResultFileError, match="checksum"):
        pt.load_result(path)


def test_an_edited_case_is_refused(tmp_path, pem_file):
    path = _copy(pem_file, tmp_path)
    with netCDF4.Dataset(path, "a") as ds:
        ds.setncattr("case.track.rail_pad.stiffness", 4.0e7)
    with pytest.raises(ResultFileError, match=r"case\.track\.rail_pad\.stiffness = 40000000\.0 disagrees"):
        pt.load_result(path)
    path = _copy(pem_file, tmp_path, "toml.nc")
    with netCDF4.Dataset(path, "a") as ds:
        ds.case_toml = ds.case_toml.replace("n_slabs = 8", "n_slabs = 9")
    with pytest.raises(ResultFileError, match="case.track.n_slabs = 8 disagrees"):
        pt.load_result(path)
    path = _copy(pem_file, tmp_path, "both.nc")
    with netCDF4.Dataset(path, "a") as ds:  # both edited consistently: the axes still agree, the checksum not
        ds.case_toml = ds.case_toml.replace("stiffness = 6.0e7", "stiffness = 4.0e7")
        ds.setncattr("case.track.rail_pad.stiffness", 4.0e7)
    with pytest.raises(ResultFileError, match="checksum"):
        pt.load_result(path)


@pytest.mark.parametrize("failure", ["hang", "crash"])
def test_a_file_the_library_hangs_or_crashes_on_is_refused(pem_file, monkeypatch, failure):
    # corrupt HDF5 metadata can make the library loop forever or crash (a mutated file of the
    # fuzz test below did hang it); the file is parsed in a separate interpreter first, whose
    # script here stands in for the library doing so
    from pemtrack import results_io

    script = {
        "hang": "import time; time.sleep(3600)",
        "crash": "import os, signal; os.kill(os.getpid(), signal.SIGSEGV)",
    }[failure]
    monkeypatch.setattr(results_io, "_PROBE", script)
    monkeypatch.setattr(results_io, "READ_TIMEOUT_S", 1.0)
    t0 = time.monotonic()
    with pytest.raises(ResultFileError, match="did not finish reading it" if failure == "hang" else "crashed"):
        pt.load_result(pem_file)
    assert time.monotonic() - t0 < 10
    monkeypatch.undo()
    _same_axes(pt.load_result(pem_file), pt.load_result(pem_file))  # and a sound file still loads


def test_files_of_layout_2_still_load():
    # written by the previous layout (no frequency_weight, no case.analysis.quadrature): the same
    # numbers as this version's runs of the case they hold. Not bitwise: a kernel that sums in
    # another order changes every result at round-off, which the car body acceleration (recovered
    # from displacement differences, so amplified by 1/(ω Δt)²) shows at up to 7e-9 of its peak
    data = os.path.join(os.path.dirname(__file__), "data")
    pem = pt.load_result(os.path.join(data, "layout2_pem.nc"))
    mc = pt.load_result(os.path.join(data, "layout2_mc.nc"))
    assert pem.case.analysis.quadrature == "spacing" and pt.load_assessment(os.path.join(data, "layout2_pem.nc")) == []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        now = pt.pem(pem.case, outputs=pem.outputs)
        again = pt.monte_carlo(mc.case, mc.n_samples, seed=mc.seed, outputs=mc.outputs, keep=mc.kept)

    def same(stored, fresh):
        np.testing.assert_allclose(fresh, stored, rtol=0, atol=ROUND_OFF * np.max(np.abs(stored)))

    for name in pem.outputs:
        stored = pem.psd(name)
        np.testing.assert_allclose(now.psd(name), stored, rtol=F32, atol=ROUND_OFF * np.max(stored))
        same(pem.sd(name), now.sd(name))
    for name in mc.outputs:
        same(mc.sd(name), again.sd(name))
    same(mc.samples("wheel_rail_force_1"), again.samples("wheel_rail_force_1"))


def test_another_layout_version_is_refused(tmp_path, pem_file):
    path = _copy(pem_file, tmp_path)
    with netCDF4.Dataset(path, "a") as ds:
        ds.pemtrack_format = np.int32(1)
    with pytest.raises(ResultFileError, match=r"layout version 1; this pemtrack \(3\) reads versions 2, 3"):
        pt.load_result(path)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    kind=st.sampled_from(["flip", "zero", "truncate", "random"]),
    where=st.floats(0.0, 1.0),
    length=st.integers(1, 8192),
    seed=st.integers(0, 2**32 - 1),
)
def test_a_mutated_file_gives_the_result_or_a_result_file_error(
    tmp_path_factory, pem_file, pem_result, kind, where, length, seed
):
    data = bytearray(open(pem_file, "rb").read())
    at = int(where * (len(data) - 1))
    end = min(len(data), at + length)
    if kind == "flip":
        data[at:end] = bytes(b ^ 0xFF for b in data[at:end])
    elif kind == "zero":
        data[at:end] = bytes(end - at)
    elif kind == "random":
        data[at:end] = random.Random(seed).randbytes(end - at)
    else:
        del data[at:]
    path = tmp_path_factory.mktemp("mutated") / "m.nc"
    path.write_bytes(bytes(data))
    try:
        back = pt.load_result(path)
    except ResultFileError as e:
        assert str(e).startswith(f"{path}: ")
        return
    # bytes no check covers (free space, an attribute such as the history): the same result
    for name in pem_result.outputs:
        np.testing.assert_allclose(back.psd(name), pem_result.psd(name), rtol=F32, atol=0)
        np.testing.assert_array_equal(back.sd(name), pem_result.sd(name))


# ----------------------------------------------------------------------------
# writing: atomic, interruptible
# ----------------------------------------------------------------------------


def test_a_failed_write_leaves_no_file_and_keeps_the_old_one(tmp_path, pem_result, monkeypatch):
    path = tmp_path / "pem.nc"
    pt.save_result(pem_result, path)
    before = path.read_bytes()
    from pemtrack import results_io

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(results_io, "_digest", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        pt.save_result(pem_result, path)
    monkeypatch.undo()
    calls = []
    real = netCDF4.Dataset.createVariable

    def interrupted(self, name, *a, **k):
        calls.append(name)
        if len(calls) == 10:
            raise KeyboardInterrupt
        return real(self, name, *a, **k)

    monkeypatch.setattr(netCDF4.Dataset, "createVariable", interrupted)
    with pytest.raises(KeyboardInterrupt):
        pt.save_result(pem_result, path)
    assert len(calls) == 10
    assert sorted(os.listdir(tmp_path)) == ["pem.nc"] and path.read_bytes() == before


def test_a_ctrl_c_the_library_swallows_still_stops_the_write(tmp_path, pem_result, monkeypatch):
    # netCDF4 encodes attributes under a bare `except:`: a Ctrl-C landing there raised a
    # KeyboardInterrupt that it swallowed, and the write (and `pemtrack run`) went on. Here a
    # SIGINT arrives inside such a swallowing call, as it did at random in the subprocess test
    path = tmp_path / "pem.nc"
    real = netCDF4.Dataset.setncatts

    def swallowing(self, attrs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)  # Python code: the handler runs here and raises
        except:  # noqa: E722 - the library's pattern
            pass
        return real(self, attrs)

    monkeypatch.setattr(netCDF4.Dataset, "setncatts", swallowing)
    with pytest.raises(KeyboardInterrupt):
        pt.save_result(pem_result, path)
    assert os.listdir(tmp_path) == []  # and nothing left behind


_WRITER = textwrap.dedent(
    """
    import sys, warnings
    warnings.simplefilter("ignore")
    import pemtrack as pt
    from pemtrack.testing import reduced_case
    res = pt.pem(reduced_case(n_freq=48, f_max=40.0))
    print("ready", flush=True)
    while True:
        pt.save_result(res, sys.argv[1], pseudo=True)
    """
)


@pytest.mark.subprocess
def test_ctrl_c_while_writing_exits_within_a_second_and_leaves_no_partial_file(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.path.join(os.path.dirname(__file__), "..", "python")}
    rng = random.Random(0)
    for i in range(6):
        folder = tmp_path / f"run{i}"
        folder.mkdir()
        target = folder / "pem.nc"
        proc = subprocess.Popen(
            [sys.executable, "-c", _WRITER, str(target)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env
        )
        try:
            assert proc.stdout.readline().strip() == b"ready"
            time.sleep(rng.uniform(0.05, 0.6))
            proc.send_signal(signal.SIGINT)
            t0 = time.perf_counter()
            proc.wait(timeout=5)
            waited = time.perf_counter() - t0
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        assert waited < 1.0, f"exit {waited:.2f} s after SIGINT"
        assert b"KeyboardInterrupt" in proc.stderr.read()
        assert [f for f in os.listdir(folder) if f != "pem.nc"] == []
        if target.exists():  # a complete file from an earlier round
            assert pt.load_result(target).has_pseudo
