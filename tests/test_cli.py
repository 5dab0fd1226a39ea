"""The `pemtrack` command on a light case: init, run, study, errors and Ctrl-C."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import pemtrack as pt
from pemtrack import cli
from pemtrack.testing import reduced_case

pytestmark = pytest.mark.filterwarnings("ignore:German")

OUTS = ["wheel_rail_force_1", "rail_acceleration"]


@pytest.fixture(scope="module")
def light_file(tmp_path_factory) -> str:
    """analysis.n_freq = 4, f_max = 20 Hz, 8 slabs, observation point 31.875 m, window 2 + 5 m."""
    case = reduced_case(n_freq=4, f_max=20.0)
    assert (case.track.n_slabs, case.analysis.observation_points) == (8, (31.875,))
    path = tmp_path_factory.mktemp("case") / "light.toml"
    pt.save_case(case, path)
    return str(path)


def test_init_writes_the_paper_case_and_refuses_to_overwrite(tmp_path, capsys):
    path = tmp_path / "case.toml"
    assert cli.main(["init", str(path)]) == 0
    assert pt.load_case(path) == pt.Case.paper()
    assert "# [N/m]" in path.read_text(encoding="utf-8")
    assert cli.main(["init", str(path)]) == 2
    assert "exists" in capsys.readouterr().err
    path.write_text("", encoding="utf-8")
    assert cli.main(["init", str(path), "--force"]) == 0
    assert pt.load_case(path) == pt.Case.paper()


def test_run_with_monte_carlo_writes_results_figures_and_the_summary(light_file, tmp_path, capsys):
    pytest.importorskip("xarray")
    pytest.importorskip("matplotlib")
    out = tmp_path / "out"
    assert cli.main(["run", light_file, "--out", str(out), "--mc", "16", "--outputs", *OUTS]) == 0
    stdout = capsys.readouterr().out
    assert "max PSD" in stdout and "wheel_rail_force_1" in stdout and "MC / PEM - 1" in stdout
    for name in (
        "pem.nc",
        "monte_carlo.nc",
        "case.toml",
        "summary.txt",
        "overview.png",
        "psd_wheel_rail_force_1.png",
        "psd_rail_acceleration.png",
        "sd_pem_vs_monte_carlo.png",
    ):
        assert (out / name).stat().st_size > 0, name
    case = pt.load_case(light_file)
    res = pt.load_result(out / "pem.nc")
    direct = pt.pem(case, outputs=OUTS)
    for name in OUTS:  # the PSD stored in float32, the SD in float64
        np.testing.assert_allclose(res.psd(name), direct.psd(name), rtol=2.0**-24, atol=0)
        np.testing.assert_array_equal(res.sd(name), direct.sd(name))
    assert pt.report.format_summary(res) in stdout
    mc = pt.load_result(out / "monte_carlo.nc")
    assert isinstance(mc, pt.MonteCarloResult) and mc.n_samples == 16
    np.testing.assert_array_equal(mc.sum_sq, pt.monte_carlo(case, n_samples=16, outputs=OUTS).sum_sq)


def test_run_stores_an_aligned_comfort_and_safety_table(light_file, tmp_path, capsys):
    pytest.importorskip("netCDF4")
    out = tmp_path / "out"
    outs = ["car_body_acceleration", "car_body_pitch_acceleration", "wheel_rail_force_1"]
    assert cli.main(["run", light_file, "--out", str(out), "--no-figures", "--outputs", *outs]) == 0
    text = (out / "summary.txt").read_text(encoding="utf-8")
    block = text.split("Comfort and safety over the observation window")[1].strip().splitlines()[2:]  # past the header
    rows = pt.load_assessment(out / "pem.nc")
    assert len(block) == len(rows) > 0
    # the value column right-aligned at one place whatever the label's length
    ends = {len(line.rsplit(" ", 1)[0]) for line in block}
    assert len(ends) == 1, block
    assert [r["quantity"] for r in rows] == [line[: len(r["quantity"])] for line, r in zip(block, rows, strict=True)]


def test_study_by_parameter_writes_tables_and_figures(light_file, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "study"
    rc = cli.main(
        [
            "study",
            light_file,
            "--param",
            "track.rail_pad.stiffness",
            "--values",
            "2e7",
            "4e7",
            "--out",
            str(out),
            "--outputs",
            *OUTS,
        ]
    )
    assert rc == 0
    stdout = capsys.readouterr().out
    assert "study of track.rail_pad.stiffness [N/m]" in stdout
    stem = out / "study_track_rail_pad_stiffness"
    for suffix in (".txt", ".csv", "_max_psd.png", "_mean_sd.png"):
        assert stem.with_name(stem.name + suffix).exists(), suffix
    table = pt.study(pt.load_case(light_file), "track.rail_pad.stiffness", [2e7, 4e7], outputs=OUTS)
    assert (out / "study_track_rail_pad_stiffness.csv").read_text(encoding="utf-8") == table.to_csv()


def test_paper_speed_study(light_file, tmp_path):
    out = tmp_path / "speed"
    assert (
        cli.main(
            [
                "study",
                light_file,
                "--paper",
                "speed",
                "--out",
                str(out),
                "--no-figures",
                "--outputs",
                "car_body_acceleration",
            ]
        )
        == 0
    )
    text = (out / "study_analysis_speed_kmh.csv").read_text(encoding="utf-8")
    assert [line.split(",")[1] for line in text.splitlines()[1:]] == ["200.0", "250.0", "300.0", "350.0"]


def test_paper_table4_runs_all_six_parameter_rows(light_file, tmp_path, monkeypatch):
    study_mod = sys.modules["pemtrack.study"]
    calls = []

    def fake(p, threads, progress=None):
        calls.append(p.case)
        return [
            {
                "output": "x",
                "unit": "N",
                "max_psd": 1.0,
                "psd_unit": "(N)²/Hz",
                "frequency": 1.0,
                "time": 0.0,
                "mean_sd": 1.0,
            }
        ]

    monkeypatch.setattr(study_mod, "_summary_of", fake)
    out = tmp_path / "t4"
    assert cli.main(["study", light_file, "--paper", "table4", "--out", str(out), "--no-figures"]) == 0
    assert len(calls) == 30
    names = sorted(p.name for p in out.glob("*.csv"))
    assert names == sorted(f"study_{p.replace('.', '_')}.csv" for p, _ in study_mod.PAPER_STUDIES["table4"])
    assert calls[0].track.rail_pad.stiffness == 2e7 and calls[-1].track.fsl.damping == 1.2e5
    # the other parameters stay those of the case file
    assert all(c.track.n_slabs == 8 for c in calls)


@pytest.mark.slow
def test_paper_table4_for_real(light_file, tmp_path):
    assert (
        cli.main(
            ["study", light_file, "--paper", "table4", "--out", str(tmp_path / "t4"), "--outputs", "wheel_rail_force_1"]
        )
        == 0
    )
    assert len(list((tmp_path / "t4").glob("*_max_psd.png"))) == 6


@pytest.mark.parametrize(
    "argv, match",
    [
        (["run", "missing.toml", "--out", "x"], "missing.toml"),
        (["study", "{case}", "--param", "track.rail_pad.stifness", "--values", "1", "--out", "{tmp}"], "stifness"),
        (["study", "{case}", "--param", "track.rail_pad.stiffness", "--out", "{tmp}"], "--values"),
        (
            ["study", "{case}", "--paper", "speed", "--param", "analysis.dt", "--values", "1", "--out", "{tmp}"],
            "either",
        ),
        (["study", "{case}", "--param", "track.rail_pad.stiffness", "--values", "-5", "--out", "{tmp}"], "> 0"),
        (["run", "{bad}", "--out", "{tmp}"], r"track.rail_pad.stifness: unknown key"),
        (["run", "{case}", "--out", "{tmp}", "--threads", "0"], "threads"),
    ],
)
def test_input_errors_exit_2_with_a_message(argv, match, light_file, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[track.rail_pad]\nstifness = 2e7\n", encoding="utf-8")
    argv = [a.format(case=light_file, tmp=tmp_path / "o", bad=bad) for a in argv]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "pemtrack: error:" in err and match in err


def test_ctrl_c_prints_interrupted_and_exits_130(light_file, tmp_path, monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "run_pem", interrupted)
    assert cli.main(["run", light_file, "--out", str(tmp_path / "o")]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []  # no output folder, no temporary one


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONWARNINGS"] = "ignore"
    return env


@pytest.mark.subprocess
def test_subprocess_run_and_version(light_file, tmp_path):
    pytest.importorskip("xarray")
    out = tmp_path / "out"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "pemtrack.cli",
            "run",
            light_file,
            "--out",
            str(out),
            "--no-figures",
            "--outputs",
            "car_body_acceleration",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=_env(),
    )
    assert p.returncode == 0, p.stderr
    assert "car_body_acceleration" in p.stdout and "PEM [" in p.stderr
    assert (out / "pem.nc").exists()
    v = subprocess.run([sys.executable, "-m", "pemtrack.cli", "--version"], capture_output=True, text=True, timeout=60)
    assert v.returncode == 0 and pt.__version__ in v.stdout


@pytest.mark.subprocess
@pytest.mark.full_track
@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT")
def test_subprocess_sigint_stops_a_run_with_status_130(tmp_path):
    # a run of several seconds (the paper case: 3–5 s of work in 2026), interrupted 0.5 s after it
    # has started
    case = pt.Case.paper()
    path = tmp_path / "long.toml"
    pt.save_case(case, path)
    argv = [sys.executable, "-m", "pemtrack.cli", "run", str(path), "--out", str(tmp_path / "o"), "--no-figures"]
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    try:
        first = p.stdout.readline()  # printed just before the march starts
        assert first.startswith("pemtrack run"), first
        time.sleep(0.5)
        t0 = time.perf_counter()
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
        stopped_after = time.perf_counter() - t0
    finally:
        p.kill()
    assert p.returncode == 130, err
    assert "interrupted" in err
    assert stopped_after < 2.0
    assert not (tmp_path / "o" / "pem.nc").exists()


def test_output_folders_are_not_overwritten_and_nothing_is_left_on_failure(light_file, tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", light_file, "--out", str(out), "--no-figures", "--outputs", *OUTS]) == 0
    assert cli.main(["run", light_file, "--out", str(out), "--no-figures", "--outputs", *OUTS]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    (out / "mine.txt").write_text("x", encoding="utf-8")
    assert cli.main(["run", light_file, "--out", str(out), "--no-figures", "--force", "--outputs", *OUTS]) == 0
    assert not (out / "mine.txt").exists() and (out / "pem.nc").exists()
    assert cli.main(["run", light_file, "--out", str(tmp_path / "bad"), "--outputs", "no_such_output"]) == 2
    assert sorted(os.listdir(tmp_path)) == ["out"]  # no temporary folder, no empty folder


def test_mc_zero_negative_values_help_and_outputs(light_file, tmp_path, capsys):
    assert cli.main(["run", light_file, "--out", str(tmp_path / "o"), "--mc", "0"]) == 2
    assert "--mc: must be an integer in 1..10000000" in capsys.readouterr().err
    args = cli._parser().parse_args(["study", light_file, "--param", "x", "--values", "2e7", "-4e7", "--out", "d"])
    assert args.values == ["2e7", "-4e7"]
    assert cli.main([]) == 0
    assert "COMMAND" in capsys.readouterr().out
    assert cli.main(["outputs", light_file]) == 0
    text = capsys.readouterr().out
    assert "rail_acceleration" in text and "m/s²" in text and "rail acceleration at x = 31.875 m" in text


def test_keep_stores_the_samples(light_file, tmp_path):
    out = tmp_path / "o"
    argv = ["run", light_file, "--out", str(out), "--mc", "4", "--keep", "rail_acceleration", "--no-figures"]
    assert cli.main([*argv, "--outputs", *OUTS]) == 0
    assert pt.load_result(out / "monte_carlo.nc").kept == ("rail_acceleration",)
