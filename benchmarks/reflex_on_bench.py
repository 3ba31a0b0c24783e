"""Reflex thresholds on the bench: how the default p_g, K, q_fs, p_ss behave on real physics.

    PYTHONPATH=src python benchmarks/reflex_on_bench.py [--seed 1]

Scripted (experimenter) manoeuvres of the MuJoCo bench, the pressure sensor read as the
controller reads it (divider volts with the bench's noise and ADC), the opening command taken
as the scripted motor command < 0:

1. ``pick_and_place``: the whole task with a firm grasp (no slip should be reported while the
   object is held; the release is an opening, which disarms);
2. ``gentle lift + unload``: close until 4 N on the thumb pad, lift, then open very slowly
   (motor −0.02) until the object slides out — a slow then fast slip;
3. ``gentle lift + shake``: close until 3 N, lift, then jerk the wrist down and up (5 cm in
   80 ms) — the load changes that the anti-slip reflex exists for;
4. jerks of 8 cm after a 5 N grasp (about 5 N = 1.7 V after the lift, above p_g) in closed
   loop with the Controller holding the motor (no voluntary command), ``standard`` vs
   ``tactile``: does the anti-slip reflex keep the object?

(Scenario 2 unloads by opening, which disarms the detector by design: no slip is expected.)

For each it prints the detections of ``detect_slips`` with the defaults, where they fall
(held or not, by the truth), and the values ``myotact suggest-reflex``'s heuristic proposes from
scenario 1. The numbers go into docs/control.md.
"""
from __future__ import annotations

import argparse

import numpy as np

from myotact.bench import Bench
from myotact.bench import scripted
from myotact.config import Config
from myotact.control import detect_slips
from myotact.control.suggest import suggest_reflex


class Recorder:
    def __init__(self):
        self.p, self.motor, self.z, self.force = [], [], [], []

    def __call__(self, bench: Bench) -> None:
        pv, _ = bench.sensor_volts()
        self.p.append(pv)
        self.motor.append(float(bench.data.ctrl[0]) if bench.data.ctrl.size else 0.0)
        tr = bench.truth()
        self.z.append(float(tr.object_pos[2]))
        self.force.append(tr.pressure_force_n)

    def arrays(self):
        return (np.asarray(self.p), np.asarray(self.motor), np.asarray(self.z),
                np.asarray(self.force))


def scenario_pick_and_place(bench: Bench, rec: Recorder) -> None:
    scripted.pick_and_place(bench, on_tick=rec)


def scenario_unload(bench: Bench, rec: Recorder) -> None:
    scripted.grasp_to_force_and_lift(bench, 4.0, lift_m=0.08, on_tick=rec)
    scripted.hold(bench, 3.0, motor=-0.02, on_tick=rec)


def scenario_shake(bench: Bench, rec: Recorder) -> None:
    g = bench.geometry
    top = scripted.grasp_to_force_and_lift(bench, 3.0, lift_m=0.10, on_tick=rec)
    for _ in range(3):
        scripted.move_wrist(bench, top - [0, 0, 0.05], speed_m_s=0.6, quat=g.hand_quat,
                            settle_s=0.0, on_tick=rec)
        scripted.move_wrist(bench, top, speed_m_s=0.6, quat=g.hand_quat, settle_s=0.3,
                            on_tick=rec)


def closed_loop_shake(cfg: Config, condition: str, seed: int, drop_m: float = 0.08,
                      drop_s: float = 0.06, grasp_n: float = 5.0):
    """Grasp lightly (``grasp_n``, scripted; the grasp must read above p_g, 2.5 N, for the
    detector to be armed), lift 10 cm, then hand the motor to the Controller with no
    voluntary command (envelopes 0) and jerk the wrist down and up three times. Returns the
    object's final height above its start, the detections and the peak thumb force."""
    from myotact.control import Controller
    from myotact.signals import SensorFrame

    bench = Bench(cfg, seed=seed)
    g = bench.geometry
    z0 = float(bench.truth().object_pos[2])
    top = scripted.grasp_to_force_and_lift(bench, grasp_n, lift_m=0.10)
    ctrl = Controller(cfg.replace(emg={"envelope": False}), condition)
    path = scripted.shake_path(top, drop_m=drop_m, drop_s=drop_s)
    fast = slow = 0
    peak = 0.0
    for k, pos in enumerate(path):
        pv, cv = bench.sensor_volts()
        cmd = ctrl.step(SensorFrame(k * 0.001, 0.0, 0.0, pv, cv))
        fast += cmd.fast_slip
        slow += cmd.slow_slip
        bench.set_motor(cmd.motor)
        bench.set_wrist_target(pos, g.hand_quat)
        bench.step()
        peak = max(peak, bench.truth().pressure_force_n)
    held = float(bench.truth().object_pos[2]) - z0
    bench.close()
    return held, fast, slow, peak


def closed_loop_squeeze(cfg: Config, condition: str, seed: int, s_close: float = 0.5,
                        squeeze_s: float = 1.0, offset_m: float = 0.0):
    """Hand at the grasp pose around the object in the start bin; the user closes at S_f =
    ``s_close`` for ``squeeze_s`` (envelope inputs, default calibration). Returns the thumb
    force at the end and its peak."""
    from myotact.control import Controller
    from myotact.signals import SensorFrame

    bench = Bench(cfg, seed=seed)
    g = bench.geometry
    shift = offset_m * g.approach_dir
    scripted.move_wrist(bench, g.pregrasp_pos + shift, speed_m_s=0.25, quat=g.hand_quat)
    scripted.move_wrist(bench, g.grasp_pos + shift, speed_m_s=0.08, quat=g.hand_quat,
                        settle_s=0.1)
    pos0 = bench.truth().object_pos.copy()
    ctrl = Controller(cfg.replace(emg={"envelope": False}), condition)
    peak = 0.0
    for k in range(int(round(squeeze_s / 0.001))):
        pv, cv = bench.sensor_volts()
        cmd = ctrl.step(SensorFrame(k * 0.001, s_close, 0.0, pv, cv))
        bench.set_motor(cmd.motor)
        bench.step()
        peak = max(peak, bench.truth().pressure_force_n)
    end = bench.truth().pressure_force_n
    moved = float(np.linalg.norm(bench.truth().object_pos - pos0))
    bench.close()
    return end, peak, moved


def describe(name: str, cfg: Config, p, motor, z, force) -> None:
    u_open = np.maximum(-motor, 0.0)
    ev = detect_slips(p, cfg, u_open=u_open)
    lifted = z > z[0] + 0.01
    print(f"\n{name}: {p.size} ticks, peak thumb force {force.max():.1f} N "
          f"({p.max():.2f} V), object lifted {lifted.mean() * 100:.0f} % of the time, "
          f"final height {z[-1] - z[0]:+.3f} m")
    for kind, ticks in (("fast", ev.fast), ("slow", ev.slow)):
        if ticks.size:
            where = ", ".join(f"{k / 1000:.3f} s ({'lifted' if lifted[k] else 'in bin'}, "
                              f"{force[k]:.1f} N)" for k in ticks[:6])
            more = f" (+{ticks.size - 6})" if ticks.size > 6 else ""
            print(f"  {kind} slips: {ticks.size}: {where}{more}")
        else:
            print(f"  {kind} slips: 0")
    dp = np.diff(p) / 1e-3
    print(f"  raw dp/dt while holding (force > 1 N): p1 {np.percentile(dp[force[1:] > 1], 1):.1f}"
          f" V/s, p99 {np.percentile(dp[force[1:] > 1], 99):.1f} V/s")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    cfg = Config.default()
    r = cfg.reflex
    print(f"defaults: p_g {r.p_grasp_v} V, K {r.k_per_v} /V, q_fs {r.q_fast_v_per_s} V/s, "
          f"p_ss {r.p_slow_v} V over {r.slow_window_s} s; pressure low-pass "
          f"{cfg.pressure.lowpass_hz} Hz; bench noise {cfg.bench.pressure_noise_v} V")
    recs = {}
    for name, fn in (("pick_and_place", scenario_pick_and_place),
                     ("gentle lift + unload", scenario_unload),
                     ("gentle lift + shake", scenario_shake)):
        bench = Bench(cfg, seed=args.seed)
        rec = Recorder()
        fn(bench, rec)
        recs[name] = rec.arrays()
        describe(name, cfg, *recs[name])
        bench.close()
    print("\nclosed loop, three 8 cm down-and-up jerks with a 5 N grasp, no voluntary command:")
    for drop_s in (0.08, 0.06, 0.05):
        for condition in ("standard", "tactile"):
            held, fast, slow, peak = closed_loop_shake(cfg, condition, args.seed, drop_s=drop_s)
            print(f"  {drop_s * 1000:.0f} ms jerks, {condition:8s}: object {held:+.3f} m above its "
                  f"start at the end ({'held' if held > 0.05 else 'DROPPED'}), {fast} fast / "
                  f"{slow} slow slips, peak thumb force {peak:.1f} N")
    print("\nclosed loop, the user closes at S_f = 0.5 for 1 s around the object (over-grasp):")
    for k in (0.0, 0.5, 1.0, 2.0):
        c2 = cfg.replace(reflex={"k_per_v": k})
        for condition in (("standard", "tactile") if k == 1.0 else ("tactile",)):
            end, peak, _ = closed_loop_squeeze(c2, condition, args.seed)
            print(f"  K = {k:.1f} /V, {condition:8s}: thumb force {end:.1f} N after 1 s "
                  f"(peak {peak:.1f} N)")
    print("closed loop, full closing (S_f = 1) for 1 s at the fingertips (hand 20 mm short):")
    for k in (0.0, 1.0, 2.0):
        c2 = cfg.replace(reflex={"k_per_v": k})
        for condition in (("standard", "tactile") if k == 1.0 else ("tactile",)):
            end, peak, moved = closed_loop_squeeze(c2, condition, args.seed, s_close=1.0,
                                                   offset_m=-0.020)
            print(f"  K = {k:.1f} /V, {condition:8s}: thumb force {end:.1f} N (peak "
                  f"{peak:.1f} N), object moved {moved * 1000:.0f} mm")
    p, motor, _, _ = recs["pick_and_place"]
    s = suggest_reflex(p, cfg, u_open_segments=np.maximum(-motor, 0.0))
    print(f"\nsuggest-reflex on pick_and_place: p_g {s.p_grasp_v:.3g} V, K {s.k_per_v:.3g} /V, "
          f"q_fs {s.q_fast_v_per_s:.3g} V/s, p_ss {s.p_slow_v:.3g} V (hold {s.hold_v:.3g} V, "
          f"noise {s.noise_v:.3g} V, dp_f/dt sigma {s.derivative_sigma_v_per_s:.3g} V/s)")


if __name__ == "__main__":
    main()
