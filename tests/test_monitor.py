"""Motion monitor core (issue 4, item 2): window statistics against closed forms, pose/IMU channels
against the twin's exact kinematics, window expiry, warm-up, STALE, malformed input, levels,
batch/replay equal to live."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from vtwin.ops.criteria import CriteriaSet, Criterion, OperationMode, iso2631_wf, load_criteria
from vtwin.ops.monitor import (LEVELS, MonitorConfig, MonitorConfigError, MotionMonitor, central_rate,
                           monitor_recording, window_statistics)
from vtwin.hydro.vessel import load_vessel, vessel_from_text

G = 9.81  # wtiv.yaml environment.gravity_m_s2
P1 = "P1_main_crane_rest"


@pytest.fixture(scope="module")
def wtiv_vessel():
    return load_vessel("wtiv")


def _crit(cid, location, channel, statistic, limit, unit, **kw):
    return Criterion(id=cid, mode="test", location=location, channel=channel, statistic=statistic,
                     limit=limit, unit=unit, source="test", **kw)


def _set(*crits):
    return CriteriaSet(modes={"test": OperationMode("test", "hand-made", tuple(crits))}, path="(test)")


ACCZ = _set(_crit("acc_z_rms", P1, "acc_z", "rms", 0.2, "m/s2"))


def _feed_sine_imu(mon, t, amp, period, point=P1):
    f = np.zeros((t.size, 3))
    f[:, 2] = G + amp * np.sin(2 * np.pi * t / period)
    for ti, fi in zip(t, f):
        mon.add_imu(point, ti, fi, (0.0, 0.0, 0.0), frame=point)


# ----------------------------------------------------------------------------- closed forms
def test_sine_statistics_closed_forms():
    """rms = A/sqrt2, tz = T, max_abs = A, weighted rms = A/sqrt2 |W_f(1/T)| for a sine."""
    A, T, dt = 0.3, 8.0, 0.05
    t = np.arange(0.0, 50 * T, dt)  # 50 whole periods, endpoint excluded: the mean of sin^2 is exact
    x = A * np.sin(2 * np.pi * t / T)
    s = window_statistics(t, x, weighted=True)
    assert s.n == t.size and s.duration_s == pytest.approx(t[-1] - t[0])
    assert s.rms == pytest.approx(A / math.sqrt(2), rel=1e-9)  # exact over whole periods up to rounding
    assert abs(s.mean) < 1e-12
    assert s.max_abs == pytest.approx(A, rel=1e-12)  # the sample at T/4 is the crest
    # forward differences: Tz = T (1 + (w dt)^2 / 24) = T (1 + 6.4e-5), and the n - 1 difference
    # quotients miss one sample of the whole periods (O(1/n) = 6e-5 here; measured total 1.3e-4)
    assert s.tz_s == pytest.approx(T, rel=3e-4)
    assert s.significant == pytest.approx(2 * s.rms)
    # resampling to a 5-smooth FFT length leaves the sine off-bin: leakage through the slowly
    # varying W_f (|W_f| changes 3 % between 0.1 and 0.15 Hz) is well below 1 %
    ref = A / math.sqrt(2) * abs(iso2631_wf(1 / T))
    assert s.weighted_rms == pytest.approx(ref, rel=0.01)


def test_sine_statistics_on_jittered_stamps():
    """Non-uniform stamps (+-20 % jitter): rms and tz still those of the sine."""
    rng = np.random.default_rng(3)
    A, T = 1.0, 10.0
    t = np.cumsum(0.05 * (1 + 0.2 * rng.uniform(-1, 1, 20000)))
    x = A * np.sin(2 * np.pi * t / T)
    s = window_statistics(t, x, weighted=True)
    # the record is not a whole number of periods (1 part in ~100 of a period): 1 % covers it
    assert s.rms == pytest.approx(A / math.sqrt(2), rel=0.01)
    assert s.tz_s == pytest.approx(T, rel=0.01)
    assert s.weighted_rms == pytest.approx(A / math.sqrt(2) * abs(iso2631_wf(1 / T)), rel=0.02)


def test_white_noise_statistics_closed_forms():
    """iid Gaussian noise: rms = sigma, mean 0 and tz = pi sqrt2 dt (var of forward differences 2 sigma^2/dt^2)."""
    rng = np.random.default_rng(7)
    n, dt, sigma = 24000, 0.05, 0.5
    t = np.arange(n) * dt
    x = sigma * rng.standard_normal(n)
    s = window_statistics(t, x)
    # 4 standard errors: std of a sample std is sigma / sqrt(2n) (0.46 %), of the mean sigma / sqrt(n)
    assert s.rms == pytest.approx(sigma, rel=4 / math.sqrt(2 * n))
    assert abs(s.mean) < 4 * sigma / math.sqrt(n)
    # var(dx/dt) has relative standard error about sqrt(3/n) (neighbouring differences share a
    # sample); tz goes with its square root: 4 * 0.5 * sqrt(3/n) = 2.2 %
    assert s.tz_s == pytest.approx(math.pi * math.sqrt(2) * dt, rel=2 * math.sqrt(3 / n) * 2)


def test_central_rate_matches_numpy_gradient():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.02, 0.08, 500))
    x = np.sin(t) + 0.1 * rng.standard_normal(500)
    assert np.allclose(central_rate(t, x), np.gradient(x, t), rtol=1e-12, atol=1e-12)  # same formula


# ----------------------------------------------------------------------------- kinematics vs the twin
@pytest.fixture(scope="module")
def twin_run():
    from vtwin.hydro.model import build_model, load_database
    from vtwin.signals.spectra import jonswap
    from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin
    from vtwin.hydro.waves import WaveField

    m = build_model("wtiv")
    ds = load_database(m, build=False)
    # a coarse radiation fit (order 4 instead of 10: 1 s instead of 4 s on a loaded machine) is enough:
    # these tests check the monitor against the kinematics of whatever run it is fed, not the hydrodynamics
    twin = TimeDomainTwin(m, ds, radiation_max_order=4, radiation_tol=0.2)
    wf = WaveField.from_spectrum(lambda w: jonswap(w, 3.0, 9.0, 3.3), math.radians(135.0), seed=1,
                                 omega_min=float(ds.omega.min()), omega_max=float(ds.omega.max()),
                                 n_components=100, duration_s=60.0)
    res = twin.simulate(wf, SimulationOptions(duration_s=60.0, dt_s=0.1, ramp_s=10.0))
    return m, res


def _twin_monitor(m, res, *, twist=True, window_s=600.0, criteria=ACCZ):
    from vtwin.dynamics.relative_motion import relative_elevation_series
    from vtwin.dynamics.timedomain import point_kinematics

    mon = MotionMonitor(m.vessel, criteria, MonitorConfig(window_s=window_s))
    rates = point_kinematics(m, m.vessel.loading.cog, res.x, res.v, res.a)["body_rates"]
    mon.add_pose_batch(res.t, res.x)
    if twist:
        mon.add_twist_batch(res.t, np.hstack([res.v[:, :3], rates]))
    kin = {}
    for p, r in m.vessel.points.items():
        kin[p] = k = point_kinematics(m, r, res.x, res.v, res.a)
        mon.add_imu_batch(p, res.t, k["specific_force"], k["body_rates"])
    for p, r in m.vessel.watch_points.items():
        rel, _ = relative_elevation_series(m, res.waves, r, res.t, res.x, ramp_s=10.0)
        mon.add_relative_batch(p, res.t, rel)
    return mon, kin


def test_point_offsets_equal_model(twin_run, wtiv_vessel):
    m, _ = twin_run
    mon = MotionMonitor(wtiv_vessel, ACCZ)
    for p, r in wtiv_vessel.points.items():
        assert np.allclose(mon.offsets[p], m.point_offset(r), atol=1e-12)  # same transform, rounding only


def test_pose_channels_equal_point_kinematics(twin_run):
    """disp_z, vel_z (twist) and acc_z (IMU) equal point_kinematics of the run; vel_z from differences close."""
    m, res = twin_run
    mon, kin = _twin_monitor(m, res)
    mon_d, _ = _twin_monitor(m, res, twist=False)
    assert np.abs(res.x[:, 3]).max() > 0.002 and np.abs(res.x[:, 2]).max() > 0.1  # the sea moves the hull
    for p, k in kin.items():
        t, dz = mon.series(p, "disp_z")
        assert np.array_equal(t, res.t)
        assert np.allclose(dz, k["disp_earth"][:, 2], rtol=0, atol=1e-12)  # same formula, rounding only
        _, vz = mon.series(p, "vel_z")
        assert np.allclose(vz, k["vel_earth"][:, 2], rtol=0, atol=1e-12)
        _, az = mon.series(p, "acc_z")
        assert np.allclose(az, k["acc_ship"][:, 2], rtol=0, atol=1e-12)
        _, ay = mon.series(p, "acc_y")
        assert np.allclose(ay, k["acc_ship"][:, 1], rtol=0, atol=1e-12)
        # central differences at dt = 0.1 s: error ~ (w dt)^2 / 6 of the rate, 0.2 % at 1 rad/s;
        # ends are one-sided (first order); 2 % of the rms over the interior bounds both
        _, vd = mon_d.series(p, "vel_z")
        ref = k["vel_earth"][:, 2]
        err = np.abs(vd - ref)[1:-1].max()
        assert err < 0.02 * ref.std(), (p, err, ref.std())
    s = mon.statistics("vessel", "inclination")
    incl = np.arccos(np.cos(res.x[:, 3]) * np.cos(res.x[:, 4]))
    assert s.max_abs == pytest.approx(incl.max(), rel=1e-12)
    assert mon.statistics("vessel", "roll").rms == pytest.approx(res.x[:, 3].std(), rel=1e-12)


def test_large_angle_kinematics_exact(twin_run):
    """Synthetic 6-DOF motion with 0.3 rad roll, 0.2 rad pitch and 0.5 rad yaw: disp_z and vel_z (twist)
    equal point_kinematics (exact rigid body, not linearised)."""
    from vtwin.dynamics.timedomain import point_kinematics

    m, _ = twin_run
    t = np.arange(0.0, 30.0, 0.05)
    amp = np.array([1.0, 2.0, 1.5, 0.3, 0.2, 0.5])
    w = np.array([0.3, 0.4, 0.7, 0.5, 0.9, 0.2])
    x = amp * np.sin(np.outer(t, w))
    v = amp * w * np.cos(np.outer(t, w))
    a = -amp * w ** 2 * np.sin(np.outer(t, w))
    rates = point_kinematics(m, m.vessel.loading.cog, x, v, a)["body_rates"]
    mon = MotionMonitor(m.vessel, ACCZ)
    mon.add_pose_batch(t, x)
    mon.add_twist_batch(t, np.hstack([v[:, :3], rates]))
    for p, r in m.vessel.points.items():
        k = point_kinematics(m, r, x, v, a)
        assert np.allclose(mon.series(p, "disp_z")[1], k["disp_earth"][:, 2], rtol=0, atol=1e-12)
        assert np.allclose(mon.series(p, "vel_z")[1], k["vel_earth"][:, 2], rtol=0, atol=1e-12)
        lin = x[:, 2] + (x[:, 3] * m.point_offset(r)[1] - x[:, 4] * m.point_offset(r)[0])
        if p != "cog":  # the linearised displacement differs by metres here: the check has teeth
            assert np.abs(lin - k["disp_earth"][:, 2]).max() > 0.05


def test_twist_at_other_stamps_is_interpolated(twin_run):
    """A twist stream offset by half a step still gives vel_z (angles interpolated) close to exact."""
    from vtwin.dynamics.timedomain import point_kinematics

    m, res = twin_run
    mon = MotionMonitor(m.vessel, ACCZ)
    mon.add_pose_batch(res.t, res.x)
    k = point_kinematics(m, m.vessel.points[P1], res.x, res.v, res.a)
    tt = res.t[:-1] + 0.05
    v_mid = 0.5 * (res.v[:-1] + res.v[1:])
    mon.add_twist_batch(tt, np.hstack([v_mid[:, :3], 0.5 * (k["body_rates"][:-1] + k["body_rates"][1:])]))
    t, vz = mon.series(P1, "vel_z")
    assert np.array_equal(t, tt)
    ref = 0.5 * (k["vel_earth"][:-1, 2] + k["vel_earth"][1:, 2])
    # midpoint averages of smooth signals: O((w dt)^2/8) of the rate, well below 1 % of its rms
    assert np.abs(vz - ref).max() < 0.01 * ref.std()


# ----------------------------------------------------------------------------- window, warm-up, staleness
def test_window_expiry_drops_old_samples(wtiv_vessel):
    """A large excursion before the window no longer counts; n is the samples of the last window_s."""
    cfg = MonitorConfig(window_s=100.0, stale_after_s=2.0)
    mon = MotionMonitor(wtiv_vessel, ACCZ, cfg)
    t = np.arange(0.0, 300.0, 0.1)
    f = np.zeros((t.size, 3))
    f[:, 2] = G + 0.1 * np.sin(2 * np.pi * t / 7.0)
    f[t < 150, 2] += 5.0 * (t[t < 150] > 100)  # a 5 m/s^2 step between 100 s and 150 s
    for ti, fi in zip(t, f):
        mon.add_imu(P1, ti, fi, (0.0, 0.0, 0.0))
    s = mon.statistics(P1, "acc_z", now_s=t[-1])
    assert s.n == np.count_nonzero(t >= t[-1] - 100.0)
    assert s.max_abs < 0.11  # only the sine is left
    early = mon.statistics(P1, "acc_z", now_s=160.0)  # the buffer still holds it before an evaluate
    assert early is not None and early.max_abs > 5.0
    mon.evaluate(t[-1])
    assert mon._imu[P1].t[mon._imu[P1].start] >= t[-1] - 100.0  # evaluate dropped the rest


def test_buffers_grow_and_slide(wtiv_vessel):
    """Many more samples than the initial capacity: memory stays bounded by the window, data intact."""
    mon = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=50.0))
    t = np.arange(0.0, 1000.0, 0.01)  # 100,000 samples, 5,000 per window
    for ti in t:
        mon.add_imu(P1, ti, (0.0, 0.0, G + math.sin(ti)), None)
    buf = mon._imu[P1]
    assert buf.t.shape[0] <= 4 * 8192  # window + margin is 6,000 samples: capacity stays a few times that
    tw, v = mon.series(P1, "acc_z", now_s=t[-1])
    assert np.allclose(v, np.sin(tw), atol=1e-12) and tw[0] >= t[-1] - 50.0 - 1e-9


def test_warm_up_flag(wtiv_vessel):
    cfg = MonitorConfig(window_s=100.0, min_fill=0.9)
    mon = MotionMonitor(wtiv_vessel, ACCZ, cfg)
    t = np.arange(0.0, 120.0, 0.1)
    for ti in t[t <= 50.0]:
        mon.add_imu(P1, ti, (0.0, 0.0, G + 0.05 * math.sin(ti)), (0.0, 0.0, 0.0))
    r = mon.evaluate(50.0)
    assert r.warming_up and r.filled_s == pytest.approx(50.0)
    assert r.results[0].level == "OK"  # levels come from the partial window meanwhile
    for ti in t[(t > 50.0) & (t <= 95.0)]:
        mon.add_imu(P1, ti, (0.0, 0.0, G + 0.05 * math.sin(ti)), (0.0, 0.0, 0.0))
    r = mon.evaluate(95.0)
    assert not r.warming_up and r.filled_s == pytest.approx(95.0)


def test_stale_after_no_data_and_no_data_for_missing_channel(wtiv_vessel):
    crits = _set(_crit("acc_z_rms", P1, "acc_z", "rms", 0.2, "m/s2"),
                 _crit("acc_z_rms", "P5_helideck", "acc_z", "rms", 0.2, "m/s2"),
                 _crit("roll", "vessel", "roll", "rms", 0.05, "rad"))
    mon = MotionMonitor(wtiv_vessel, crits, MonitorConfig(window_s=60.0, stale_after_s=2.0))
    t = np.arange(0.0, 30.0, 0.05)
    for ti in t:
        mon.add_imu(P1, ti, (0.0, 0.0, G + 0.05 * math.sin(ti)), (0.0, 0.0, 0.0))
        mon.add_pose(ti, (0.0, 0.0, 0.0, 0.01 * math.sin(ti), 0.0, 0.0))
    live = {r.name: r for r in mon.evaluate(t[-1] + 1.0).results}
    assert live["test/acc_z_rms/P1_main_crane_rest"].level == "OK"
    assert live["test/acc_z_rms/P1_main_crane_rest"].age_s == pytest.approx(1.0)
    assert live["test/acc_z_rms/P5_helideck"].level == "NO_DATA"  # never published: passes through
    assert live["test/roll/vessel"].level == "OK"
    late = {r.name: r for r in mon.evaluate(t[-1] + 2.5).results}
    assert late["test/acc_z_rms/P1_main_crane_rest"].level == "STALE"
    assert late["test/acc_z_rms/P1_main_crane_rest"].result.level == "OK"  # the data alone would say OK
    assert late["test/roll/vessel"].level == "STALE"
    assert late["test/acc_z_rms/P5_helideck"].level == "NO_DATA"
    gone = {r.name: r for r in mon.evaluate(t[-1] + 100.0).results}  # the window holds nothing any more
    assert gone["test/acc_z_rms/P1_main_crane_rest"].level == "STALE"
    assert gone["test/acc_z_rms/P1_main_crane_rest"].result.level == "NO_DATA"
    # data resume: fresh again
    mon.add_imu(P1, t[-1] + 100.0, (0.0, 0.0, G), (0.0, 0.0, 0.0))
    mon.add_imu(P1, t[-1] + 100.1, (0.0, 0.0, G + 0.01), (0.0, 0.0, 0.0))
    back = {r.name: r for r in mon.evaluate(t[-1] + 100.2).results}
    assert back["test/acc_z_rms/P1_main_crane_rest"].level == "OK"


def test_future_stamp_is_not_fresh(wtiv_vessel):
    """A sample stamped after now_s does not make a quiet channel look fresh."""
    mon = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=60.0, stale_after_s=2.0))
    for ti in np.arange(0.0, 10.0, 0.1):
        mon.add_imu(P1, ti, (0.0, 0.0, G + 0.01 * math.sin(ti)), None)
    mon.add_imu(P1, 1e6, (0.0, 0.0, G), None)  # clock glitch
    r = mon.evaluate(15.0).results[0]
    assert r.level == "STALE" and r.age_s == pytest.approx(15.0 - 9.9)
    only_future = MotionMonitor(wtiv_vessel, ACCZ)
    only_future.add_imu(P1, 1e6, (0.0, 0.0, G), None)
    only_future.add_imu(P1, 1e6 + 1, (0.0, 0.0, G), None)
    r = only_future.evaluate(15.0).results[0]
    assert r.result.level == "NO_DATA" and r.level == "STALE"  # seen, but nothing usable up to now


# ----------------------------------------------------------------------------- malformed input
def test_malformed_inputs_counted_never_raise(wtiv_vessel):
    mon = MotionMonitor(wtiv_vessel, ACCZ)
    nan, inf = math.nan, math.inf
    assert mon.add_pose(0.0, (0, 0, 0, 0, 0, 0))
    assert not mon.add_pose(0.1, (0, 0, nan, 0, 0, 0))                 # NaN in pose
    assert not mon.add_pose(0.1, (0, 0, inf, 0, 0, 0))                 # infinite
    assert not mon.add_pose(0.1, (0, 0, 0, 0, 0, 0), frame="map")      # wrong frame
    assert not mon.add_pose(0.0, (0, 0, 0, 0, 0, 0))                   # repeated stamp
    assert not mon.add_pose(-1.0, (0, 0, 0, 0, 0, 0))                  # non-monotonic
    assert not mon.add_pose(0.1, (0, 0, 0))                            # wrong length
    assert not mon.add_pose(0.1, "abcdef")                             # not numbers
    assert not mon.add_pose(nan, (0, 0, 0, 0, 0, 0))                   # bad stamp
    assert mon.add_pose(0.1, (0, 0, 0, 0, 0, 0))
    assert mon.add_imu(P1, 0.0, (0, 0, G), (0, 0, 0), frame=P1)
    assert not mon.add_imu(P1, 0.1, (nan, nan, nan), (nan, nan, nan))  # all NaN
    assert mon.add_imu(P1, 0.1, (nan, nan, G), (nan, nan, nan))         # unmeasured axes are fine
    assert not mon.add_imu(P1, 0.2, (0, 0, G), (0, 0, 0), frame="world")  # IMU frame must be the point
    assert not mon.add_imu(P1, 0.2, (0, inf, G), (0, 0, 0))
    assert not mon.add_imu("no_such_point", 0.2, (0, 0, G), (0, 0, 0))
    assert not mon.add_imu(None, 0.2, (0, 0, G), (0, 0, 0))
    assert not mon.add_probe("p", 0.0, (0.0, 0.0), nan)
    assert not mon.add_twist(0.0, (0, 0, 0, 0, 0, 0), frame="base_link")
    r = mon.evaluate(0.2)
    assert r.malformed == {
        "pose": {"nan": 1, "inf": 1, "wrong_frame": 1, "repeated_stamp": 1, "non_monotonic": 1,
                 "bad_shape": 2, "bad_stamp": 1},
        "imu/P1_main_crane_rest": {"nan": 1, "wrong_frame": 1, "inf": 1},
        "imu/no_such_point": {"unknown_point": 1}, "imu/<invalid>": {"unknown_point": 1},
        "probe/p": {"nan": 1}, "twist": {"wrong_frame": 1}}
    assert r.samples["pose"] == 2 and r.samples["imu/P1_main_crane_rest"] == 2
    # the partially measured sample has acc_x NaN: left out of acc_x (one sample: too few for
    # statistics), kept for acc_z
    assert mon.series(P1, "acc_x")[0].size == 1 and mon.statistics(P1, "acc_x") is None
    assert mon.statistics(P1, "acc_z").n == 2


def test_batch_validation_equals_live(wtiv_vessel):
    """The same bad sequence through the batch methods gives the same counts and the same buffer."""
    nan = math.nan
    t = np.array([0.0, 0.1, 0.1, 0.05, 0.2, nan, 0.3, 0.4, 0.5])
    f = np.tile([0.0, 0.0, G], (t.size, 1))
    f[4] = (nan, nan, nan)  # with w NaN too: malformed
    f[6] = (nan, 0.1, G)
    f[7] = (0.0, math.inf, G)
    w = np.zeros((t.size, 3))
    w[4] = nan
    pose = np.zeros((t.size, 6))
    pose[8, 2] = nan
    live, batch = MotionMonitor(wtiv_vessel, ACCZ), MotionMonitor(wtiv_vessel, ACCZ)
    for i in range(t.size):
        live.add_imu(P1, t[i], f[i], w[i])
        live.add_pose(t[i], pose[i])
    assert batch.add_imu_batch(P1, t, f, w) == 4
    assert batch.add_pose_batch(t, pose) == 5
    assert live.malformed == batch.malformed
    assert live.malformed["imu/P1_main_crane_rest"] == {"repeated_stamp": 1, "non_monotonic": 1, "nan": 1,
                                                         "bad_stamp": 1, "inf": 1}
    for loc, ch in ((P1, "acc_z"), (P1, "acc_x"), ("vessel", "heave")):
        a, b = live.series(loc, ch, now_s=1.0), batch.series(loc, ch, now_s=1.0)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert batch.add_imu_batch("nope", t, f, w) == 0 and batch.malformed["imu/nope"] == {"unknown_point": t.size}
    assert batch.add_pose_batch(t, np.zeros((3, 6))) == 0  # shape mismatch: counted, no exception
    assert batch.add_pose_batch(t, pose, frame="odom") == 0
    assert batch.malformed["pose"]["wrong_frame"] == t.size


def test_roll_and_yaw_unwrapped_across_pi(wtiv_vessel):
    """Angles from quaternions come in (-pi, pi]: roll and yaw are unwrapped (as read_recording does)."""
    mon = MotionMonitor(wtiv_vessel, ACCZ)
    t = np.arange(0.0, 20.0, 0.1)
    ang = math.pi - 0.05 + 0.1 * np.sin(t)  # oscillates about pi - 0.05, crossing +-pi
    wrapped = np.angle(np.exp(1j * ang))
    for ti, a in zip(t, wrapped):
        mon.add_pose(ti, (0, 0, 0, a, 0, a))
    for ch in ("roll", "yaw"):
        assert mon.statistics("vessel", ch).rms == pytest.approx(np.std(ang), rel=1e-9)  # the continuous series
    b = MotionMonitor(wtiv_vessel, ACCZ)
    b.add_pose_batch(t, np.column_stack([np.zeros((t.size, 3)), wrapped, np.zeros(t.size), wrapped]))
    for ch in ("roll", "yaw"):
        assert np.allclose(b.series("vessel", ch)[1], mon.series("vessel", ch)[1], atol=1e-12)


# ----------------------------------------------------------------------------- levels
@pytest.mark.parametrize("amp, level", [(0.1, "OK"), (0.25, "WARN"), (0.4, "ERROR")])
def test_levels_follow_amplitude_across_the_limit(wtiv_vessel, amp, level):
    """rms of a sine A/sqrt2 against 0.2 m/s^2 (WARN from 0.8): 0.071 OK, 0.177 WARN, 0.283 ERROR."""
    mon = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=60.0))
    t = np.arange(0.0, 60.0, 0.05)
    _feed_sine_imu(mon, t, amp, 6.0)
    r = mon.evaluate(t[-1]).results[0]
    assert r.level == level
    assert r.value == pytest.approx(amp / math.sqrt(2), rel=1e-3)  # 10 whole periods, one extra sample


def test_level_changes_as_the_sea_grows_in_one_run(wtiv_vessel):
    mon = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=60.0))
    levels = []
    for k, amp in enumerate((0.1, 0.4, 0.1)):
        t = k * 120.0 + np.arange(0.0, 120.0, 0.05)
        _feed_sine_imu(mon, t, amp, 6.0)
        levels.append(mon.evaluate(t[-1]).results[0].level)
    assert levels == ["OK", "ERROR", "OK"]


# ----------------------------------------------------------------------------- sea state, config, replay
def test_sea_state_from_longest_probe(wtiv_vessel):
    pytest.importorskip("vtwin.ops.operability")
    cfg = MonitorConfig(window_s=1200.0)
    mon = MotionMonitor(wtiv_vessel, ACCZ, cfg)
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 900.0, 0.25)
    w = rng.uniform(0.5, 0.8, 40)
    ph = rng.uniform(0, 2 * np.pi, 40)
    eta = (0.2 * np.cos(np.outer(t, w) + ph)).sum(axis=1)
    mon.add_probe_batch("short", t[t > 800.0], (10.0, 0.0), eta[t > 800.0])
    assert mon.evaluate(t[-1]).sea_state is None  # only a 100 s record so far
    mon.add_probe_batch("long", t, (0.0, 0.0), eta)
    ss = mon.evaluate(t[-1]).sea_state
    assert ss["probe"] == "long" and ss["age_s"] == 0.0 and ss["resampled"] is False
    assert ss["hs_m"] == pytest.approx(4 * eta.std(), rel=1e-6)  # Hs = 4 sqrt(m0), m0 = the variance
    assert 2 * np.pi / 0.8 < ss["tp_s"] < 2 * np.pi / 0.5


def test_config_errors():
    with pytest.raises(MonitorConfigError, match="window_s"):
        MonitorConfig(window_s=0.0)
    with pytest.raises(MonitorConfigError, match="min_fill"):
        MonitorConfig(min_fill=1.5)


def _live_reports(mon, rec, times):
    """Feed a recording's samples one by one in stamp order and evaluate at the given times."""
    events = []
    t, P = rec.pose
    events += [(ti, 0, "pose", i) for i, ti in enumerate(t)]
    if rec.twist is not None:
        events += [(ti, 1, "twist", i) for i, ti in enumerate(rec.twist[0])]
    for k, (name, (ti_, _, _)) in enumerate(rec.imu.items()):
        events += [(ti, 2 + k, ("imu", name), i) for i, ti in enumerate(ti_)]
    events.sort(key=lambda e: (e[0], e[1]))
    out, j = [], 0
    for now in times:
        while j < len(events) and events[j][0] <= now:
            _, _, kind, i = events[j]
            if kind == "pose":
                mon.add_pose(rec.pose[0][i], rec.pose[1][i])
            elif kind == "twist":
                mon.add_twist(rec.twist[0][i], rec.twist[1][i])
            else:
                ti, f, w = rec.imu[kind[1]]
                mon.add_imu(kind[1], ti[i], f[i], w[i], frame=kind[1])
            j += 1
        out.append(mon.evaluate(now))
    return out


def test_monitor_recording_equals_live(twin_run):
    """Offline evaluation along a recording gives the live monitor's reports (equal, not close)."""
    from vtwin.dynamics.timedomain import point_kinematics

    m, res = twin_run
    imu = {}
    for p, r in m.vessel.points.items():
        k = point_kinematics(m, r, res.x, res.v, res.a)
        imu[p] = (res.t, k["specific_force"], k["body_rates"])
    rates = next(iter(imu.values()))[2]
    rec = SimpleNamespace(vessel_yaml=m.vessel.text, pose=(res.t, res.x),
                          twist=(res.t, np.hstack([res.v[:, :3], rates])), imu=imu, probes={})
    crits = _set(_crit("acc_z_rms", "*", "acc_z", "rms", 0.2, "m/s2"),
                 _crit("heave_rate", "*", "vel_z", "significant", 1.0, "m/s"),
                 _crit("roll", "vessel", "roll", "max_abs", 0.05, "rad"))
    cfg = MonitorConfig(window_s=30.0)
    off = monitor_recording(rec, crits, cfg, every_s=5.0)
    assert [r.t_s for r in off] == pytest.approx(np.arange(5.0, 60.0 + 1e-9, 5.0))
    live = _live_reports(MotionMonitor(vessel_from_text(m.vessel.text), crits, cfg), rec, [r.t_s for r in off])
    for a, b in zip(off, live):
        assert a.filled_s == b.filled_s and a.warming_up == b.warming_up
        assert [(x.name, x.level, x.value) for x in a.results] == [(x.name, x.level, x.value) for x in b.results]
    assert not off[-1].warming_up and off[0].warming_up
    final = monitor_recording(rec, crits, cfg, every_s=None)  # the final window only
    assert len(final) == 1 and final[0].t_s == res.t[-1]
    # 60 s is on the 5 s grid; the running sums (vtwin.ops.running) were extended in other chunks there: equal
    # to rounding (one ulp of the sums, not of the values' noise)
    assert [x.value for x in final[0].results] == pytest.approx([x.value for x in off[-1].results], rel=1e-12)
    assert {x.level for x in off[-1].results} <= set(LEVELS) - {"NO_DATA", "STALE"}


def test_monitor_recording_reads_a_real_recording(twin_run, tmp_path):
    """recording/1 bag written by the twin adapter, read back, monitored; vessel from /vessel/description."""
    pytest.importorskip("rosbags")
    from vtwin_recording.recording import RecordingWriter, read_recording
    from vtwin.dynamics.timedomain import point_kinematics

    m, res = twin_run
    names = list(m.vessel.points)
    with RecordingWriter(tmp_path / "bag", vessel_yaml=m.vessel.text, trial={"kind": "irregular"},
                         points=names, probes={"origin": (0.0, 0.0)}) as w:
        imu = {}
        for p in names:
            k = point_kinematics(m, m.vessel.points[p], res.x, res.v, res.a)
            imu[p] = (k["specific_force"], k["body_rates"])
        w.write_chunk(res.t, pose6=res.x, twist6=np.hstack([res.v[:, :3], imu[names[0]][1]]), imu=imu,
                      probes={"origin": res.wave_elevation()})
    rec = read_recording(tmp_path / "bag")
    reports = monitor_recording(rec, ACCZ, MonitorConfig(window_s=30.0), every_s=10.0)
    last = reports[-1]
    assert last.results[0].level in ("OK", "WARN", "ERROR") and not last.malformed
    ref = point_kinematics(m, m.vessel.points[P1], res.x, res.v, res.a)["acc_ship"][:, 2]
    tr = rec.imu[P1][0]  # stamps after the ns round trip
    sel = (tr >= last.t_s - 30.0) & (tr <= last.t_s)
    assert last.results[0].value == pytest.approx(ref[sel].std(), rel=1e-12)  # float64 round trip


def test_default_criteria_on_wtiv(twin_run):
    """The shipped criteria on the wtiv run: every result has a level, and data-backed ones are not NO_DATA."""
    try:
        cs = load_criteria()
    except Exception as exc:  # noqa: BLE001 -- the shipped file is written in parallel
        pytest.skip(f"default criteria not available: {exc}")
    m, res = twin_run
    mon, _ = _twin_monitor(m, res, window_s=60.0, criteria=cs)
    rep = mon.evaluate(res.t[-1])
    assert rep.results and {r.level for r in rep.results} <= set(LEVELS)
    no_data = [r.name for r in rep.results if r.level == "NO_DATA"]
    assert not no_data, no_data
    assert not rep.warming_up


def test_gaps_counted_and_reported(wtiv_vessel):
    """A hole from 19.9 s to 25 s in the IMU stream (max_gap_s 1 s): one gap counted, max_gap_s = 5.1 s."""
    mon = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=60.0, max_gap_s=1.0))
    t = np.arange(0.0, 40.0, 0.1)
    t = t[(t < 20.0) | (t >= 25.0)]
    batch = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=60.0, max_gap_s=1.0))
    f = np.column_stack([np.zeros((t.size, 2)), G + 0.05 * np.sin(t)])
    for ti, fi in zip(t, f):
        mon.add_imu(P1, ti, fi, None)
    assert batch.add_many(imu={P1: (t, f, None)}) == {f"imu/{P1}": t.size}
    for m in (mon, batch):
        r = m.evaluate(t[-1])
        assert r.gaps == {f"imu/{P1}": 1}
        assert r.results[0].max_gap_s == pytest.approx(5.1)


# ----------------------------------------------------------------------------- one sample far ahead (issue 16)
def test_one_future_stamped_sample_blinds_nothing(wtiv_vessel):
    """The issue's probe: one IMU sample stamped 100 s ahead. It used to be accepted, every good sample after
    it was refused as non-monotonic and the stream stayed STALE for the rest of the run. Now it is held,
    dropped as ``future_stamp`` by the next sample, and the stream goes on; the other streams never notice."""
    mon = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=30.0, stale_after_s=2.0))
    t = np.arange(0.0, 60.0, 0.05)
    f = np.column_stack([np.zeros((t.size, 2)), G + 0.1 * np.sin(2 * np.pi * t / 8.0)])
    accepted = 0
    for i, (ti, fi) in enumerate(zip(t, f)):
        accepted += mon.add_imu(P1, ti, fi, None)
        mon.add_pose(ti, (0.0, 0.0, 0.01 * math.sin(ti), 0.0, 0.0, 0.0))
        if i == 400:  # t = 20 s
            assert not mon.add_imu(P1, ti + 100.0, fi, None)  # held, not accepted
    assert accepted == t.size  # every good sample, the one after the glitch included
    r = mon.evaluate(float(t[-1]))
    assert r.malformed == {f"imu/{P1}": {"future_stamp": 1}}
    assert r.results[0].level == "OK" and r.samples[f"imu/{P1}"] == t.size


def test_a_real_jump_is_kept_after_one_sample_and_batch_equals_live(wtiv_vessel):
    """A jump confirmed by the next sample is a gap (counted), not an outlier; the batch path, cut anywhere,
    gives the live path's buffer and counts: held samples cross batch boundaries."""
    t = np.concatenate([np.arange(0.0, 10.0, 0.1), [500.0], np.arange(10.0, 12.0, 0.1),  # an outlier
                        np.arange(30.0, 32.0, 0.1),  # a real gap of 18 s
                        [31.95, 40.0, 40.0, 31.0, 40.1, 40.2]])  # held, repeated, back in time, confirmed
    pose = np.zeros((t.size, 6))
    pose[:, 2] = np.sin(t)
    live = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=600.0))
    for ti, pi in zip(t, pose):
        live.add_pose(ti, pi)
    for cuts in ([], [100], [101], [50, 100, 121, 140], list(range(1, t.size))):
        batch = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=600.0))
        n = sum(batch.add_pose_batch(t[a:b], pose[a:b]) for a, b in zip([0, *cuts], [*cuts, t.size]))
        assert batch.malformed == live.malformed, cuts
        a, b = live.series("vessel", "heave", now_s=41.0), batch.series("vessel", "heave", now_s=41.0)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]), cuts
        assert n == a[0].size
    assert live.malformed["pose"] == {"future_stamp": 1, "non_monotonic": 1, "repeated_stamp": 1}
    assert 500.0 not in live.series("vessel", "heave", now_s=41.0)[0]
    r = live.evaluate(40.2)
    assert r.gaps["pose"] == 2  # 11.9 -> 30.0 and 31.95 -> 40.0


def test_a_clock_restart_is_followed_and_batch_equals_live(wtiv_vessel):
    """A replay started again (the stamps go back 50 s and continue): the stream follows the new time
    (``clock_restart``: its old samples dropped) instead of refusing every sample from then on; one late
    sample far back, not followed, is only ``non_monotonic``. The batch path, cut anywhere, agrees."""
    t = np.concatenate([np.arange(0.0, 60.0, 0.1), [5.0], np.arange(60.0, 70.0, 0.1),  # one late sample
                        np.arange(20.0, 40.0, 0.1)])  # the restart
    pose = np.zeros((t.size, 6))
    pose[:, 2] = np.cos(t)
    live = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=600.0))
    for ti, pi in zip(t, pose):
        live.add_pose(ti, pi)
    assert live.malformed["pose"] == {"non_monotonic": 1, "clock_restart": 1}
    tt = live.series("vessel", "heave", now_s=40.0)[0]
    assert tt[0] == pytest.approx(20.0) and tt[-1] == pytest.approx(39.9) and tt.size == 200
    for cuts in ([], [600], [601], [702], [300, 701, 703, 800], list(range(1, t.size, 7))):
        batch = MotionMonitor(wtiv_vessel, ACCZ, MonitorConfig(window_s=600.0))
        for a, b in zip([0, *cuts], [*cuts, t.size]):
            batch.add_pose_batch(t[a:b], pose[a:b])
        assert batch.malformed == live.malformed, cuts
        a, b = live.series("vessel", "heave", now_s=40.0), batch.series("vessel", "heave", now_s=40.0)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]), cuts
