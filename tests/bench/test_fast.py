"""The bench's compiled per-tick path (myotact.bench.fast, ``Bench(compiled=True)``, the default)
against its Python reference (``compiled=False``): two benches driven by the same inputs read
the same sensor volts, write the same motor set-points and mocap targets tick by tick, and end
with the same physics (every comparison exact: the same floats)."""
import math

import numpy as np
import pytest

from myotact.bench import Bench
from myotact.bench import fast as kernels
from myotact.config import Config
from myotact.control.fast import FastController
from myotact.devices.bench import BenchDevice
from myotact.bench.scripted import min_jerk_path


def twins(cfg=None, seed=3):
    cfg = cfg or Config.default()
    ref, fast = Bench(cfg, seed=seed, compiled=False), Bench(cfg, seed=seed)
    assert fast.compiled and not ref.compiled
    return ref, fast


def snapshot(b: Bench):
    """What the per-tick path writes: motor (ctrl, act), mocap target, arm limit."""
    d = b.data
    return (float(d.ctrl[0]), float(d.act[0]), d.mocap_pos[0].tolist(), b._motor,
            b._K[kernels.WD_LIM] if b.compiled else b._wd_lim)


def assert_same_physics(ref: Bench, fast: Bench, what: str):
    for name in ("qpos", "qvel", "act", "ctrl", "mocap_pos", "mocap_quat", "sensordata"):
        a, b = getattr(ref.data, name), getattr(fast.data, name)
        assert np.array_equal(a, b), f"{what}: data.{name} differ by {np.max(np.abs(a - b))}"
    assert ref.time == fast.time


def script(b: Bench, push_m: float = 0.12):
    """Wrist targets (n, 3) and raw sEMG (n, 2): reach, approach, close by sEMG, lift, carry, set
    down, push ``push_m`` into the plate (the arm's force limit), open, withdraw."""
    g = b.geometry
    segs = []
    last = [b.data.mocap_pos[0].copy()]

    def go(target, speed, flex=0.0, ext=0.0, settle_s=0.0):
        a, target = last[0], np.asarray(target, float)
        n = max(1, int(math.ceil(np.linalg.norm(target - a) / speed / 0.001)))
        m = int(settle_s * 1000)
        segs.append((np.concatenate([np.array(list(min_jerk_path(a, target, n))),
                                     np.repeat(target[None], m, 0)]),
                     flex, ext))
        last[0] = target

    go(g.pregrasp_pos, 0.25)
    go(g.grasp_pos, 0.08, settle_s=0.05)
    go(g.grasp_pos, 1.0, flex=0.5, settle_s=0.7)
    go(g.grasp_pos + [0, 0, 0.10], 0.12)
    go(g.place_pos + [0, 0, 0.10], 0.15)
    go(g.place_pos + [0, 0, -push_m], 0.08, settle_s=0.3)        # into the plate
    go(g.place_pos + [0, 0, -push_m], 1.0, ext=0.8, settle_s=0.4)  # open
    go(g.place_pos - 0.07 * g.approach_dir + [0, 0, 0.05], 0.1)
    path = np.concatenate([s[0] for s in segs])
    act = np.concatenate([np.repeat([[s[1], s[2]]], len(s[0]), 0) for s in segs])
    rng = np.random.default_rng(7)
    emg = act * rng.standard_normal(act.shape) / math.sqrt(2 / math.pi) + \
        1e-4 * rng.standard_normal(act.shape)
    return path, emg


def run_closed_loop(b: Bench, path, emg, condition="tactile"):
    """The closed loop of benchmarks/bench_physics.py; per tick what both paths produce."""
    ctrl = FastController(b.config, condition)
    dev = BenchDevice(b, None)
    dev.push_emg(emg)
    out = []
    for p in path.tolist():
        b.set_wrist_target(p)
        frame = dev.read()
        dev.write(ctrl.step(frame))
        out.append(((frame.pressure, frame.contact_raw), snapshot(b)))
    return out


def assert_same_ticks(a, b, what):
    assert len(a) == len(b)
    for k, (x, y) in enumerate(zip(a, b)):
        assert x == y, f"{what}: tick {k}: reference {x} vs compiled {y}"


def test_a_closed_loop_with_grasp_lift_push_and_opening_is_identical():
    """About 7 s: every tick's volts, motor, target and limit the same, the same physics after;
    the trial grasps, lifts, pushes into the plate with the arm's limit active, and opens."""
    ref, fast = twins()
    path, emg = script(ref)
    runs = [run_closed_loop(b, path, emg) for b in (ref, fast)]
    assert_same_ticks(*runs, "closed loop")
    assert_same_physics(ref, fast, "closed loop")
    volts = np.array([r[0] for r in runs[1]])
    limits = np.array([r[1][4] for r in runs[1]])
    motor = np.array([r[1][3] for r in runs[1]])
    assert len(path) > 4096                          # a second noise block drawn
    assert volts[:, 0].max() > 1.0 and np.count_nonzero(volts[:, 1]) > 500   # grasped
    assert np.count_nonzero(np.isfinite(limits)) > 50                        # limit active
    assert motor.max() > 0.3 and motor.min() < -0.3                          # closed, opened
    pos = fast.object_pose()[0]
    assert np.linalg.norm(pos[:2] - fast.geometry.end_bin_centre[:2]) < 0.02  # carried over


@pytest.mark.parametrize("variant", [
    {"adc_bits": 0},
    {"proportional_grip": False},
    {"pressure_creep_per_decade": 0.0, "pressure_tau_s": 0.0, "pressure_hysteresis": 0.0},
    {"wrist_force_max_n": 0.0},
    {"pressure_failed": True},
    {"contact_failed": True, "pressure_noise_v": 0.0},
], ids=lambda v: ",".join(v))
def test_config_variants_and_failed_sensors(variant):
    cfg = Config.default().replace(bench=variant)
    ref, fast = twins(cfg, seed=5)
    path, emg = script(ref)
    n = 4500                                           # through the grasp and the lift
    runs = [run_closed_loop(b, path[:n], emg[:n], "standard") for b in (ref, fast)]
    assert_same_ticks(*runs, f"variant {variant}")
    assert_same_physics(ref, fast, f"variant {variant}")
    volts = np.array([r[0] for r in runs[1]])
    if variant.get("pressure_failed"):
        assert np.all(volts[:, 0] == 0.0)
    if variant.get("contact_failed"):
        assert np.all(volts[:, 1] == 0.0)


def test_reset_with_a_seed_and_set_state_restore_the_same_fabric_and_noise():
    ref, fast = twins(seed=11)
    path, emg = script(ref)
    first = [run_closed_loop(b, path[:2600], emg[:2600]) for b in (ref, fast)]
    assert_same_ticks(*first, "before the snapshot")
    states = [b.state() for b in (ref, fast)]
    for b in (ref, fast):                  # load the fabric, then restore the earlier state
        run_closed_loop(b, path[2600:3000], emg[2600:3000])
    for b, s in zip((ref, fast), states):
        b.set_state(s)
    again = [run_closed_loop(b, path[2600:3400], emg[2600:3400]) for b in (ref, fast)]
    assert_same_ticks(*again, "after set_state")
    assert_same_physics(ref, fast, "after set_state")
    assert max(v[0][0] for v in again[1]) > 0.5      # the fabric read a grasp after the restore
    for b in (ref, fast):
        b.reset(seed=4)
    reseeded = [run_closed_loop(b, path[:1500], emg[:1500]) for b in (ref, fast)]
    assert_same_ticks(*reseeded, "after reset(seed=4)")
    fresh = Bench(Config.default(), seed=4)
    assert [r[0] for r in run_closed_loop(fresh, path[:1500], emg[:1500])] == \
        [r[0] for r in reseeded[1]]                  # the same as a fresh bench of that seed


def test_odd_motor_commands_and_targets_take_the_same_path():
    ref, fast = twins(seed=2)
    g = ref.geometry
    cmds = [math.nan, 2.0, -3.0, 1, 0, 0.25, -0.0, 1e-300, -1.0, 0.999]
    rows = []
    for b in (ref, fast):
        out = []
        for k, u in enumerate(cmds * 40):
            b.set_wrist_target(g.home_pos + [0.0, 0.0, 0.0005 * (k % 7)], g.hand_quat)
            b.set_motor(u)
            b.step()
            out.append((snapshot(b), b.sensor_volts()))
        rows.append(out)
    assert_same_ticks(*rows, "odd commands")
    assert_same_physics(ref, fast, "odd commands")
    for b in (ref, fast):
        with pytest.raises(ValueError, match="wrist target position"):
            b.set_wrist_target((math.nan, 0.0, 0.0))


def test_the_default_bench_is_compiled_and_its_kernels_refuse_other_types():
    b = Bench(Config.default(), seed=0)
    assert b.compiled
    with pytest.raises(TypeError):
        kernels.volts(0, 0.0, b.data.sensordata.astype(np.float32), b._noise_a, b._K, b._J)
    assert len(kernels.volts.signatures) == 1 and len(kernels.motor.signatures) == 1


def test_the_fused_device_tick_is_the_three_calls():
    """BenchDevice.tick(FastController) (one compiled call for volts, controller, motor) gives
    the frames, commands and physics of read → step → write on the reference bench; with the
    reference Controller it is those three calls."""
    from myotact.control import Controller
    ref, fast = twins(seed=6)
    path, emg = script(ref)
    n = 5200                                         # grasp, lift, carry; a second noise block
    runs = []
    for b, fused in ((ref, False), (fast, True)):
        ctrl = FastController(b.config, "tactile")
        dev = BenchDevice(b, None)
        dev.push_emg(emg[:n])
        out = []
        for p in path[:n].tolist():
            b.set_wrist_target(p)
            if fused:
                frame, cmd = dev.tick(ctrl)
            else:
                frame = dev.read()
                cmd = ctrl.step(frame)
                dev.write(cmd)
            assert dev.last_command is cmd
            out.append((frame, cmd, snapshot(b)))
        runs.append(out)
    assert_same_ticks(*runs, "fused tick")
    assert_same_physics(ref, fast, "fused tick")
    assert max(r[0].pressure for r in runs[1]) > 1.0
    b = Bench(Config.default(), seed=6)
    frame, cmd = BenchDevice(b, None).tick(Controller(b.config, "tactile"))
    assert b.time == pytest.approx(0.001) and cmd.t == frame.t == 0.0


def test_a_simulated_participants_trial_is_the_same_on_either_bench():
    """The study's trial loop (``study.trial.run_trial``: a calibrated tactile participant,
    FastController) records the same signals, to the bit, on the compiled and the reference
    bench."""
    from myotact.participants import Participant, Population
    from myotact.study.trial import calibrate_participant, run_trial
    results = []
    for compiled in (True, False):
        p = Participant(Population().draw("T01", np.random.default_rng(0)))
        cfg = Config.default()
        cfg = cfg.replace(calibration=calibrate_participant(p, cfg).as_config_section())
        bench = Bench(cfg, seed=0, compiled=compiled)
        r = run_trial(p, bench, FastController(cfg, "tactile"), limit_s=8.0,
                      rng=np.random.default_rng(1), render_current=False)
        results.append((r, bench.state()))
    (a, sa), (b, sb) = results
    assert a.steps == b.steps and a.score == b.score and a.success == b.success
    assert set(a.signals) == set(b.signals) and len(a.signals) > 10
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name], equal_nan=True), name
    assert np.array_equal(sa, sb)
    assert a.signals["pressure"].max() > 0.5        # the participant grasped the object


def _kernel_percepts(b: Bench):
    """Bench.proprioception's values through :func:`kernels.proprio` (the fused trial loop's)."""
    d, out = b.data, np.zeros(9)
    kernels.proprio(d.sensordata, b._K, b._J, d.efc_force, d.efc_id, d.efc_type, d.nefc, out, 0)
    return out


@pytest.mark.parametrize("wrist_force_max_n", [None, 0.0])
def test_the_proprioception_and_target_kernels_are_the_reference_methods(wrist_force_max_n):
    """Along the grasp, lift, push and opening, every 10 ticks: the proprio kernel reads what
    ``Bench.proprioception`` returns (wrist, weld force, finger speed, stall, fall), and the
    wrist-target kernel on the compiled twin writes what ``set_wrist_target`` writes on the
    reference (the arm's limit active while pushing into the plate)."""
    cfg = Config.default()
    if wrist_force_max_n is not None:
        cfg = cfg.replace(bench={"wrist_force_max_n": wrist_force_max_n})
    ref, fast = twins(cfg)
    path, emg = script(ref)
    quat = np.array([0.9, 0.1, -0.2, 0.3])             # not unit: normalised by both
    dev_r, dev_f = BenchDevice(ref, None), BenchDevice(fast, None)
    dev_r.push_emg(emg)
    dev_f.push_emg(emg)
    c_r, c_f = FastController(cfg, "tactile"), FastController(cfg, "tactile")
    stalled = force = 0
    wt = np.zeros(7)
    for k, p in enumerate(path.tolist()):
        if k % 10 == 0:
            pr = fast.proprioception()
            v = _kernel_percepts(fast)
            assert v.tolist() == [*pr.wrist_pos.tolist(), *pr.wrist_force_n.tolist(),
                                  pr.finger_speed_m_s, float(pr.stalled),
                                  float(pr.object_fell)], k
            stalled += pr.stalled
            force += np.linalg.norm(pr.wrist_force_n) > 5.0
            ref.set_wrist_target(p, quat)
            wt[:3], wt[3:] = p, quat
            d = fast.data
            assert kernels.wrist_target(wt, d.sensordata, d.mocap_pos, d.mocap_quat, d.efc_force,
                                        d.efc_id, d.efc_type, d.nefc, fast._K, fast._J) == 0
            assert np.array_equal(ref.data.mocap_pos, fast.data.mocap_pos), k
            assert np.array_equal(ref.data.mocap_quat, fast.data.mocap_quat), k
        for b, dev, c in ((ref, dev_r, c_r), (fast, dev_f, c_f)):
            dev.write(c.step(dev.read()))
    assert_same_physics(ref, fast, "targets by the kernel")
    assert stalled > 5 and force > 5                   # the grasp stalled, the push was felt
    d = fast.data
    before = (d.mocap_pos.copy(), d.mocap_quat.copy(), fast._K.copy(), fast._J.copy())
    for bad, code in (([math.nan, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0], 1),
                      ([0.0, 11.0, 0.3, 1.0, 0.0, 0.0, 0.0], 1),
                      ([0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0], 2),
                      ([0.0, 0.0, 0.3, math.inf, 0.0, 0.0, 0.0], 2)):
        assert kernels.wrist_target(np.array(bad), d.sensordata, d.mocap_pos, d.mocap_quat,
                                    d.efc_force, d.efc_id, d.efc_type, d.nefc, fast._K,
                                    fast._J) == code
    after = (d.mocap_pos, d.mocap_quat, fast._K, fast._J)   # refused: nothing written
    assert all(np.array_equal(a, b) for a, b in zip(before, after))
