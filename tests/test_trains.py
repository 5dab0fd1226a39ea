"""Trains: several cars on one track, their validation against independent references, and the
vehicle presets.

References: the textbook full-car equations (:func:`pemtrack.testing.full_car_matrices`) for the
natural frequencies, the frequency-domain solution of each car on a rigid track with all wheel
lags (:func:`pemtrack.testing.rigid_track_pseudo`), Monte Carlo for the flexible track, and the
published natural frequencies of the preset cars.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

import pemtrack as pt
from pemtrack import _core, vehicles
from pemtrack.case_file import case_from_toml, case_to_toml
from pemtrack.testing import (
    assert_within_sampling_error,
    full_car_matrices,
    reduced_case,
    rigid_case,
    rigid_track_pseudo,
)

pytestmark = pytest.mark.filterwarnings("ignore:German")


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes()


def train_case(n_cars: int, gap: float = 5.0, n_slabs: int = 36, x_obs: float = 150.0, **analysis) -> pt.Case:
    """The reduced case's track lengthened to ``n_slabs`` slabs, a train of the paper's car, the
    observation point where the whole train has run onto the track."""
    window = {k: analysis.pop(k) for k in ("window_before", "window_after") if k in analysis}
    case = reduced_case(n_slabs=n_slabs, **analysis).replace("analysis.observation_points", (x_obs,))
    for k, v in window.items():
        case = case.replace(f"analysis.{k}", v)
    return case.replace("vehicle", pt.Train.of(pt.Vehicle(), n_cars, gap))


# ----------------------------------------------------------------------------
# a one-car train is the vehicle case
# ----------------------------------------------------------------------------


def test_a_one_car_train_is_bitwise_the_vehicle_case():
    case = reduced_case(n_freq=12)
    train = case.replace("vehicle", pt.Train(cars=(case.vehicle,)))
    a, b = pt.pem(case, threads=2), pt.pem(train, threads=2)
    assert [o.name for o in a.plan.outputs] == [o.name for o in b.plan.outputs]
    assert same_bits(a.data, b.data)
    keep = ["wheel_rail_force_1"]
    ma = pt.monte_carlo(case, 40, seed=2, outputs=keep, keep=keep, threads=2)
    mb = pt.monte_carlo(train, 40, seed=2, outputs=keep, keep=keep, threads=2)
    for name in ("sum", "sum_sq", "kept_samples", "exceed_steps"):
        assert same_bits(getattr(ma, name), getattr(mb, name)), name


def test_a_train_is_its_cars_block_diagonal():
    cars = (pt.Vehicle(), vehicles.high_speed_trailer_car(), vehicles.high_speed_motor_car())
    train = pt.Train(cars=cars, gaps=(5.0, 4.4))
    big = [m.reshape(30, 30) for m in _core.vehicle_matrices(train)]
    for k, car in enumerate(cars):
        block = slice(10 * k, 10 * (k + 1))
        for got, want in zip(big, _core.vehicle_matrices(car), strict=True):
            np.testing.assert_array_equal(got[block, block], want.reshape(10, 10))
        for got in big:  # no coupling between cars but through the track
            rest = np.delete(got[block], np.s_[10 * k : 10 * (k + 1)], axis=1)
            assert not rest.any()
    # wheels numbered from the front, each car's behind the one before
    assert train.wheel_offsets[4] == cars[0].wheel_offsets[-1] + 5.0
    assert train.lead_distances == (0.0, 25.0, 25.0 + 19.875 + 4.4)


# ----------------------------------------------------------------------------
# natural frequencies: presets against the textbook equations and their source
# ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "car",
    [pt.Vehicle(), vehicles.high_speed_trailer_car(), vehicles.high_speed_motor_car()],
    ids=["paper", "trailer", "motor"],
)
def test_natural_frequencies_equal_an_independent_eigen_solve_of_the_textbook_equations(car):
    M, _, K = full_car_matrices(car)
    clamped = slice(0, 6)  # wheels held: the body modes
    want = np.sqrt(scipy.linalg.eigh(K[clamped, clamped], M[clamped, clamped], eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(_core.vehicle_natural_frequencies(car, math.inf), want, rtol=1e-9)
    kh = 1.4e9  # on contact springs (the half car: kh under each wheel of the half matrices)
    want = np.sqrt(scipy.linalg.eigh(K / 2 + np.diag([0.0] * 6 + [kh] * 4), M / 2, eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(_core.vehicle_natural_frequencies(car, kh), want, rtol=1e-9)


@pytest.mark.parametrize(
    "car, published",
    [
        # Zeng et al. (2014), Table 1: car body bounce, pitch; bogie bounce, pitch (Hz); the motor
        # car's bogie values are labelled the other way round in the source
        (vehicles.high_speed_trailer_car(), [0.75, 0.84, 6.00, 7.10]),
        (vehicles.high_speed_motor_car(), [0.84, 0.97, 4.78, 6.28]),
    ],
    ids=["trailer", "motor"],
)
def test_preset_natural_frequencies_are_those_the_source_publishes(car, published):
    # the source gives two decimals of one-body estimates (its 0.84 Hz pitch is the car body on
    # the series springs with the bogies held: 0.837 Hz; the coupled mode is 0.835 Hz): within
    # 1 % (a factor 2 in either suspension would move the frequencies by 20-40 %)
    f = _core.vehicle_natural_frequencies(car, math.inf)
    # ascending: car body bounce and pitch, then each bogie mode twice (the two bogies')
    np.testing.assert_allclose(f[2::2], f[3::2], rtol=1e-3)
    np.testing.assert_allclose(f[[0, 1, 2, 4]], sorted(published), rtol=1e-2)


def test_a_trains_natural_frequencies_are_its_cars():
    cars = (vehicles.high_speed_trailer_car(), vehicles.high_speed_motor_car())
    f = _core.vehicle_natural_frequencies(pt.Train(cars=cars, gaps=(4.4,)), math.inf)
    each = np.sort(np.concatenate([_core.vehicle_natural_frequencies(c, math.inf) for c in cars]))
    np.testing.assert_allclose(f, each, rtol=1e-12)


# ----------------------------------------------------------------------------
# rigid track: the frequency-domain solution with all wheel lags
# ----------------------------------------------------------------------------

RIGID_OUTPUTS = [
    "wheel_rail_force_1",
    "wheel_rail_force_5",
    "wheel_rail_force_8",
    "car_body_acceleration",
    "car_body_acceleration@car2",
    "bogie_2_pitch_acceleration@car2",
]


def test_a_train_on_a_rigid_track_is_the_frequency_domain_solution_with_all_wheel_lags():
    # the steady start is the exact Newmark steady state (tests/test_pem_rigid_track.py), so every
    # output time and frequency agrees to round-off; the cross-PSDs between the cars carry the
    # lags between their wheels (a car 25 m behind: the phase ω · 25 m / v)
    cars = (vehicles.high_speed_trailer_car(), vehicles.high_speed_motor_car())
    case = rigid_case(length_slabs=16, n_freq=30, f_min=0.5, f_max=80.0).replace(
        "vehicle", pt.Train(cars=cars, gaps=(4.4,))
    )
    res = pt.pem(case, outputs=RIGID_OUTPUTS)
    dt = case.analysis.dt
    s = 1j * (2 / dt) * np.tan(res.omega * dt / 2)
    ref = rigid_track_pseudo(case, res.omega, s, RIGID_OUTPUTS)
    for name in RIGID_OUTPUTS:
        want = np.abs(ref[name]) ** 2
        np.testing.assert_allclose(
            res.psd(name, per="rad/s"), np.broadcast_to(want, res.data.shape[1:]), rtol=2e-8, atol=1e-12 * want.max()
        )
    for a, b in [("wheel_rail_force_1", "wheel_rail_force_5"), ("car_body_acceleration", "car_body_acceleration@car2")]:
        want = np.conj(ref[a]) * ref[b]
        got = res.cross_psd(a, b, per="rad/s")
        np.testing.assert_allclose(got, np.broadcast_to(want, got.shape), rtol=2e-8, atol=1e-12 * np.abs(want).max())


# ----------------------------------------------------------------------------
# flexible track: Monte Carlo, and the physics of cars in a row
# ----------------------------------------------------------------------------


def test_a_three_car_train_matches_monte_carlo_on_the_flexible_track():
    # the sampling error of an SD from N Gaussian samples is 1/√(2N): 4.5 of it pointwise and 3
    # on the window mean (fixed seed), as for one car
    case = train_case(3, n_freq=16, f_max=60.0, window_before=2.0, window_after=10.0)
    outputs = ["wheel_rail_force_1", "wheel_rail_force_9", "car_body_acceleration@car3", "rail_acceleration"]
    pem = pt.pem(case, outputs=outputs, threads=2)
    mc = pt.monte_carlo(case, n_samples=200, seed=11, outputs=outputs, threads=2)
    assert_within_sampling_error(pem, mc, outputs)


@pytest.fixture(scope="module")
def three_cars():
    case = train_case(3, n_freq=24, f_max=60.0)
    outputs = [f"car_body_acceleration{s}" for s in ("", "@car2", "@car3")] + ["wheel_rail_force_5"]
    return case, pt.pem(case, outputs=outputs, threads=2)


def test_cars_of_one_type_see_the_same_car_body_sd_where_they_pass_the_same_track(three_cars):
    # car k runs lead_k behind car 1: at time t + lead_k / v it is where car 1 was at t. The car
    # bodies do not touch; what differs is the track's response to the other cars' wheels, which
    # at a car body (0.5-60 Hz, filtered by two suspension stages) is below 1e-4 (measured 3e-5,
    # part of it the linear interpolation between output times); tolerance 1e-3.
    case, res = three_cars
    t, v = res.time, case.analysis.speed
    sd1 = res.sd("car_body_acceleration")
    for k, lead in enumerate(case.vehicle.lead_distances[1:], start=2):
        earlier = t - lead / v
        valid = earlier > t[0] + 1.0  # car 1's own start transient passed
        behind = np.interp(earlier[valid], t, sd1)
        got = res.sd(f"car_body_acceleration@car{k}")[valid]
        np.testing.assert_allclose(got, behind, rtol=1e-3)


@pytest.mark.parametrize("gap", [1.0, 2.0, 5.0, 40.0])
def test_the_track_couples_the_wheels_of_neighbouring_cars(gap):
    # the leading wheel of car 2 rides on a rail already deflected by car 1's rear wheel, `gap`
    # behind it. Its force SD against a lone car's leading wheel at the same place: 30 % at 1 m,
    # 2 % at 2 m (measured), small at 5 m (a usual gap between cars), nothing at 40 m
    case = train_case(2, gap=gap, n_slabs=40, n_freq=24, f_max=60.0)
    res = pt.pem(case, outputs=["wheel_rail_force_5"], threads=2)
    lone = pt.pem(dataclasses.replace(case, vehicle=pt.Vehicle()), outputs=["wheel_rail_force_1"], threads=2)
    x5 = res.position - case.vehicle.lead_distances[1]
    inside = (x5 > lone.position[0] + 20.0) & (x5 < lone.position[-1] - 5.0)
    alone = np.interp(x5[inside], lone.position, lone.sd("wheel_rail_force_1"))
    change = np.mean(np.abs(res.sd("wheel_rail_force_5")[inside] / alone - 1))
    expected = {1.0: (0.1, 1.0), 2.0: (5e-3, 0.1), 5.0: (1e-5, 5e-3), 40.0: (0.0, 1e-5)}[gap]
    assert expected[0] < change < expected[1], (gap, change)


# ----------------------------------------------------------------------------
# names, files, errors
# ----------------------------------------------------------------------------


def test_outputs_are_numbered_from_the_front_and_suffixed_by_car():
    case = train_case(3)
    offered = pt.available_outputs(case)
    assert "wheel_rail_force_12" in offered and "wheel_rail_force_13" not in offered
    assert offered["car_body_acceleration@car3"].index == 20
    assert "car_body_acceleration@car4" not in offered
    with pytest.raises(ValueError, match=r"unknown name\(s\) \['bogie_1_acceleration@car4'\]"):
        pt.plan(case, outputs=["bogie_1_acceleration@car4"])
    names = [o.name for o in pt.plan(case).outputs]
    assert names[: len(pt.DEFAULT_OUTPUTS)] == list(pt.DEFAULT_OUTPUTS)
    assert {"wheel_rail_force_12", "car_body_acceleration@car2", "car_body_acceleration@car3"} <= set(names)
    assert {"car_body_pitch_acceleration@car2", "car_body_pitch_acceleration@car3"} <= set(names)


def test_bad_trains_are_refused_by_name():
    with pytest.raises(ValueError, match=r"^vehicle\.gaps: a train of 3 cars needs 2 gaps"):
        pt.validate(train_case(3).replace("vehicle.gaps", (5.0,)))
    with pytest.raises(ValueError, match=r"^vehicle\.gaps\[0\]: must be > 0"):
        pt.validate(train_case(2).replace("vehicle.gaps", (-1.0,)))
    with pytest.raises(ValueError, match=r"^vehicle\.cars\[1\]\.axle_distance: must be < "):
        pt.validate(train_case(2).replace("vehicle.cars[1].axle_distance", 18.0))
    with pytest.raises(TypeError, match=r"^vehicle\.cars: must be a tuple of pemtrack\.Vehicle"):
        pt.validate(train_case(2).replace("vehicle.cars", (pt.Vehicle(), "car")))
    # the track must hold the train and its run: the message says the length needed
    with pytest.raises(ValueError, match=r"track\.n_slabs: .* too short for the train \(70\.0 m .* more than 72\.5 m"):
        pt.validate(train_case(3, n_slabs=8))


def test_a_train_case_file_has_a_train_table_and_reads_back_equal(tmp_path):
    cars = (vehicles.high_speed_motor_car(), vehicles.high_speed_trailer_car())
    case = train_case(2).replace("vehicle", pt.Train(cars=cars, gaps=(4.4,)))
    text = case_to_toml(case)
    assert "[train]" in text and text.count("[[train.car]]") == 2 and "\n[vehicle]" not in text
    assert case_from_toml(text) == case
    path = tmp_path / "train.toml"
    pt.save_case(case, path)
    assert pt.load_case(path) == case
    with pytest.raises(ValueError, match=r"either a \[vehicle\] table or a \[train\]"):
        case_from_toml(text.replace("[train]", "[vehicle]\ncar_body_mass = 1.0\n\n[train]"))
    with pytest.raises(ValueError, match=r"train\.car: give each car"):
        case_from_toml(text[: text.index("[[train.car]]")])


def test_a_train_runs_from_a_case_file_on_the_command_line(tmp_path):
    from pemtrack import cli

    case = train_case(2, n_freq=6, f_max=30.0)
    path = tmp_path / "train.toml"
    pt.save_case(case, path)
    out = tmp_path / "run"
    assert cli.main(["run", str(path), "--out", str(out), "--no-figures", "--threads", "1"]) == 0
    text = (out / "summary.txt").read_text(encoding="utf-8")
    assert "wheel_rail_force_8" in text and "car_body_acceleration@car2" in text


def test_a_study_varies_one_car_of_a_train():
    case = train_case(2, n_freq=4, f_max=20.0)
    table = pt.study(case, "vehicle.cars[1].car_body_mass", [30000.0, 60000.0], outputs=["car_body_acceleration@car2"])
    sd = table.series("car_body_acceleration@car2", "mean_sd")
    # the value reached car 2 of the run: the table is the direct runs', and they differ
    for v, got in zip([30000.0, 60000.0], sd, strict=True):
        direct = pt.pem(case.replace("vehicle.cars[1].car_body_mass", v), outputs=["car_body_acceleration@car2"])
        assert got == direct.summary()[0]["mean_sd"]
    assert abs(sd[0] / sd[1] - 1) > 0.01
    from pemtrack.case_file import parse_value

    assert parse_value("vehicle.cars[1].car_body_mass", "4e4", case) == 4e4


def test_comfort_and_safety_cover_every_wheel_with_its_own_static_load():
    from pemtrack import assess

    cars = (vehicles.high_speed_motor_car(), vehicles.high_speed_trailer_car())
    case = train_case(2, n_freq=6, f_max=30.0).replace("vehicle", pt.Train(cars=cars, gaps=(4.4,)))
    outputs = [f"wheel_rail_force_{j}" for j in (1, 5, 8)]
    res = pt.pem(case, outputs=outputs, threads=2)
    loads = case.contact.wheel_loads(case.vehicle)
    assert loads[0] != loads[4]  # a 48 t and a 44 t car body
    rows = {r["quantity"] for r in assess.comfort_safety_rows(res)}
    assert {"E[max |P5|]", "E[max |P8|]"} <= rows
    # wheel 5 (car 2, the lighter) is judged against its own P0, not car 1's: a lower barrier,
    # a larger probability (a ratio of 0.12 puts the barrier near 2σ of this short band's force)
    p5 = assess.wheel_unloading(res, 5, 0.12)
    own, car1 = (
        float(assess.exceedance_probability(res, "wheel_rail_force_5", 0.12 * p0, two_sided=False))
        for p0 in (loads[4], loads[0])
    )
    assert p5 == own and own > car1
    with pytest.raises(ValueError, match=r"wheel: must be an integer in 1\.\.8"):
        assess.wheel_unloading(res, 9, 0.6)


def test_ride_comfort_of_every_cars_floor():
    from pemtrack import assess

    cars = (vehicles.high_speed_motor_car(), vehicles.high_speed_trailer_car())
    case = train_case(2, n_freq=8, f_max=30.0).replace("vehicle", pt.Train(cars=cars, gaps=(4.4,)))
    res = pt.pem(
        case, outputs=[f"car_body{b}_acceleration{c}" for c in ("", "@car2") for b in ("", "_pitch")], threads=2
    )
    half = cars[1].bogie_centre_distance / 2
    point = assess.floor_point(half, car=2)
    assert point == f"car_body_floor_acceleration@{half:g}@car2"
    # car 2's floor: its own bounce and pitch, exactly
    np.testing.assert_array_equal(
        assess.pseudo(res, point),
        res.pseudo("car_body_acceleration@car2") + half * res.pseudo("car_body_pitch_acceleration@car2"),
    )
    assert assess.floor_point(half, car=1) == assess.floor_point(half)
    rows = {r["quantity"]: r["value"] for r in assess.comfort_safety_rows(res)}
    assert rows[f"Wz (Sperling), floor @ {half:+g} m, car 2"] == assess.sperling(res, point).window
    assert f"Wz (Sperling), floor @ {cars[0].bogie_centre_distance / 2:+g} m" in rows  # car 1, unsuffixed
    with pytest.raises(KeyError, match="only a car may follow"):
        assess.sd(res, "car_body_floor_acceleration@8.75@bogie2")
    with pytest.raises(ValueError, match="car: must be an integer >= 1"):
        assess.floor_point(8.75, car=0)


def test_the_core_refuses_a_contact_limit_per_wheel_of_the_wrong_length():
    # the API passes one static load a wheel; the core checks it rather than index past the end
    case = train_case(2, n_freq=3, f_max=20.0)
    p = pt.plan(case, ["wheel_rail_force_1"])
    omega = np.ascontiguousarray(p.omega)
    with pytest.raises(RuntimeError, match="contact limits for 8 wheels"):
        _core.monte_carlo(p, omega, np.full(len(omega), 1e-4), 4, 0, [], [1.0], 1)
