"""Build a small, realistic study folder (SYSTEM.md §9) for the report tests.

* participants.csv: the shared example data set (shared/reference/example_study.csv, copied to
  data/), with its NA cells;
* stats.json: R's results on that data set (shared/reference/example_study.R.json), converted to
  the §9 layout by data/make_example_stats.py;
* sessions/<participant>.h5: recordings written with h5py in the §9 layout, with signals
  generated here from a kinematic script of one trial — reach, explore by touch (palmar and
  dorsal contacts), close (aperture falls at the motor's speed until the 2 cm cylinder stops
  it), grip force build-up read through the agreed divider curve, lift, one fast slip and its
  60 ms closing pulse (tactile), move 17.5 cm, set down in the end bin, open, release — with
  the tactor command of SYSTEM.md §9 (pulsing palmar, constant dorsal, 250 → 150 Hz sweep in a
  grasp). Failed trials drop the object and run to the 60 s limit.
* trials.csv and run.json consistent with those recordings.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import numpy as np

DATA = Path(__file__).parent / "data"
TICK_S = 0.001
PLATE_TOP_Z = 0.010
OBJECT_HALF_LEN = 0.06
START_XY = np.array([0.0, 0.0])
END_XY = np.array([0.175, 0.0])
CONFIG_TOML = """[reflex]
p_grasp_v = 1.0
k_per_v = 1.0
q_fast_v_per_s = -20.0
p_slow_v = -0.3
[feedback]
amplitude_a = 0.5
carrier_hz = 250.0
grasp_hz = 150.0
sweep_s = 2.0
pulse_hz = 4.75
"""

SCENE_XML = """<mujoco model="report-test-scene">
  <visual><global offwidth="640" offheight="480"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
             rgb1=".85 .85 .85" rgb2=".75 .75 .75"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light name="top" pos="0.1 -0.3 0.8" dir="0 0.3 -1" diffuse=".9 .9 .9"/>
    <camera name="overview" pos="0.09 -0.42 0.33" xyaxes="1 0 0 0 0.62 0.78"/>
    <geom name="table" type="plane" size="0.5 0.5 0.01" material="grid"/>
    <geom name="force_plate" type="box" pos="0.0875 0 0.005" size="0.16 0.08 0.005"
          rgba=".55 .6 .65 1"/>
    <body name="start_bin" pos="0 0 0.010">
      <geom name="start_bin_w1" type="box" pos=" 0.019 0 0.038" size="0.001 0.019 0.038" rgba=".2 .4 .8 .6"/>
      <geom name="start_bin_w2" type="box" pos="-0.019 0 0.038" size="0.001 0.019 0.038" rgba=".2 .4 .8 .6"/>
      <geom name="start_bin_w3" type="box" pos="0  0.019 0.038" size="0.019 0.001 0.038" rgba=".2 .4 .8 .6"/>
      <geom name="start_bin_w4" type="box" pos="0 -0.019 0.038" size="0.019 0.001 0.038" rgba=".2 .4 .8 .6"/>
    </body>
    <body name="end_bin" pos="0.175 0 0.010">
      <geom name="end_bin_w1" type="box" pos=" 0.019 0 0.0255" size="0.001 0.019 0.0255" rgba=".2 .7 .3 .6"/>
      <geom name="end_bin_w2" type="box" pos="-0.019 0 0.0255" size="0.001 0.019 0.0255" rgba=".2 .7 .3 .6"/>
      <geom name="end_bin_w3" type="box" pos="0  0.019 0.0255" size="0.019 0.001 0.0255" rgba=".2 .7 .3 .6"/>
      <geom name="end_bin_w4" type="box" pos="0 -0.019 0.0255" size="0.019 0.001 0.0255" rgba=".2 .7 .3 .6"/>
    </body>
    <body name="object" pos="0 0 0.071">
      <freejoint name="object_free"/>
      <geom name="object_cylinder" type="cylinder" size="0.01 0.06" density="2700"
            rgba=".8 .8 .82 1"/>
    </body>
    <body name="hand" pos="0 -0.07 0.16">
      <geom name="palm" type="box" size="0.035 0.02 0.045" rgba=".85 .7 .6 1"/>
      <geom name="finger_index" type="capsule" fromto="0.012 0.02 -0.03 0.012 0.06 -0.06" size="0.009" rgba=".85 .7 .6 1"/>
      <geom name="finger_middle" type="capsule" fromto="-0.012 0.02 -0.03 -0.012 0.06 -0.06" size="0.009" rgba=".85 .7 .6 1"/>
      <geom name="thumb" type="capsule" fromto="0 0.02 0.03 0 0.065 0.0" size="0.01" rgba=".85 .7 .6 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def pressure_v(force_n: np.ndarray) -> np.ndarray:
    """The agreed divider curve: 5 V · 1 kΩ / (1 kΩ + R_s(F)), R_s = min(1 MΩ, 10 kΩ / F)."""
    f = np.maximum(np.asarray(force_n, float), 1e-9)
    r_s = np.minimum(1e6, 1e4 / f)
    return 5.0 * 1e3 / (1e3 + r_s)


def _pressure_scalar(force_n: float) -> float:
    r_s = min(1e6, 1e4 / max(force_n, 1e-9))
    return 5.0 * 1e3 / (1e3 + r_s)


def simulate_trial(rng: np.random.Generator, tactile: bool, success: bool) -> dict:
    """One trial's recorded signals (1 kHz) and attributes."""
    speed = rng.uniform(0.85, 1.15)
    t_close = 5.0 * speed
    t_lift, t_move, t_down = t_close + 1.6, t_close + 2.8, t_close + 6.0
    t_open = t_down + 1.2
    t_slip = t_close + 2.2
    t_success = t_open + 0.9 if success else None
    t_drop = t_move + 1.2  # failed trial: the object slides out on the way
    duration = t_success if success else 60.0
    n = int(round(duration / TICK_S))
    t = np.arange(n) * TICK_S

    contacts = [(2.2 * speed, 2.6 * speed, 2, 0.6), (3.0 * speed, 3.5 * speed, 1, 0.35),
                (3.9 * speed, 4.4 * speed, 1, 0.75), (4.7 * speed, t_open + 0.3, 1, 0.55)]
    side = np.zeros(n, dtype=np.int8)
    cx = np.zeros(n)
    for a, b, s, x in contacts:
        m = (t >= a) & (t < b)
        if not success and s == 1 and b > t_drop:
            m &= t < t_drop
        side[m] = s
        cx[m] = np.clip(x + 0.03 * np.sin(2 * np.pi * 0.7 * t[m]), 0, 1)

    s_f = np.where((t >= t_close) & (t < t_open), 0.55, 0.0)
    s_f += np.where((t >= t_lift) & (t < t_down), 0.1, 0.0)
    s_x = np.where((t >= t_open) & (t < t_open + 0.8), 0.7, 0.0)
    s_x += np.where(t < 1.5, 0.4, 0.0)   # opening the hand during the reach
    s_f *= 1 + 0.05 * rng.standard_normal(n).cumsum() / np.sqrt(np.arange(1, n + 1))
    u_c = np.where(s_f > s_x, s_f, 0.0)
    u_o = np.where(s_x > s_f, s_x, 0.0)

    aperture = np.empty(n)
    force = np.zeros(n)
    fast = np.zeros(n, dtype=np.int8)
    slow = np.zeros(n, dtype=np.int8)
    a, f = 0.06, 0.0
    pulse_until = -1.0
    grasp_onset = None
    k_per_v, p_g = 1.0, 1.0
    for k in range(n):
        tk = t[k]
        if tactile and abs(tk - (t_slip + 0.003)) < TICK_S / 2:   # detected 3 ms into the drop
            fast[k] = 1
            pulse_until = tk + 0.060
        if tactile and tk < pulse_until:
            u_c[k], u_o[k] = 1.0, 0.0
        elif tactile and f > 0:
            p = _pressure_scalar(f)
            if p >= p_g and side[k] == 1:
                u_c[k] *= np.exp(-k_per_v * p)
        motor = u_c[k] - u_o[k]
        holding = side[k] == 1 and tk >= contacts[-1][0] and a <= 0.0205
        if holding and motor > 0:
            f += 60.0 * motor * TICK_S          # grip force builds while closing on the object
        elif holding:
            f -= 0.4 * f * TICK_S               # slow relaxation of the soft pads
        elif motor < 0 or side[k] != 1:
            f = max(0.0, f - 200.0 * TICK_S)
        if not success and tk >= t_drop:
            f = 0.0
        if 0 <= tk - t_slip < 0.012 and not (not success and tk >= t_drop):
            f *= 0.97                            # the fast slip: force drops 30 % in 12 ms
        a = a - 0.3 * motor * TICK_S
        a = float(np.clip(a, 0.0205 if (side[k] == 1 and tk >= contacts[-1][0] and
                                          (success or tk < t_drop)) else 0.005, 0.10))
        aperture[k] = a
        force[k] = f
    p_raw = pressure_v(force) + 0.004 * rng.standard_normal(n)
    if not tactile:
        # the offline detector on the standard condition's pressure (same core in the product)
        dp = np.diff(p_raw, prepend=p_raw[0]) / TICK_S
        cand = np.flatnonzero((dp <= -5.0) & (force > 1.0))
        if cand.size:
            fast[cand[0]] = 1

    # object: in the start bin until lifted, carried to the end bin, set down, released
    rest_z = PLATE_TOP_Z + OBJECT_HALF_LEN + 0.001
    pos = np.tile(np.r_[START_XY, rest_z], (n, 1))
    up = np.clip((t - t_lift) / 1.0, 0, 1)
    across = np.clip((t - t_move) / 2.4, 0, 1)
    down = np.clip((t - (t_down - 0.8)) / 0.8, 0, 1)
    pos[:, 2] = rest_z + 0.11 * (0.5 - 0.5 * np.cos(np.pi * up)) * (1 - down)
    pos[:, 0] = START_XY[0] + (END_XY[0] - START_XY[0]) * (0.5 - 0.5 * np.cos(np.pi * across))
    if not success:
        after = t >= t_drop
        pos[after, 0] = pos[np.argmax(after), 0]
        pos[after, 2] = PLATE_TOP_Z + 0.01   # lying on the plate between the bins
    pos[:, :2] += 0.0005 * rng.standard_normal((n, 2))
    quat = np.tile([1.0, 0, 0, 0], (n, 1))

    # tactor command (SYSTEM.md §9, step 4)
    amp = np.zeros(n)
    hz = np.zeros(n)
    env = np.zeros(n)
    if tactile:
        onset = None
        for k in range(n):
            if side[k] == 0:
                onset = None
                continue
            x = cx[k]
            amp[k] = 0.5 * np.sqrt(max(0.0, 1 - x))
            if side[k] == 2:
                hz[k], env[k] = 250.0, 1.0
                onset = None
            else:
                onset = t[k] if onset is None else onset
                env[k] = abs(np.sin(2 * np.pi * 4.75 * (t[k] - onset)))
                p = _pressure_scalar(force[k])
                if p >= p_g:
                    grasp_onset = t[k] if grasp_onset is None else grasp_onset
                    hz[k] = max(150.0, 250.0 - 100.0 * (t[k] - grasp_onset) / 2.0)
                else:
                    grasp_onset = None
                    hz[k] = 250.0
    contact_raw = np.where(side == 0, 0.0,
                           np.where(side == 1, 0.5 + 4.0 * 0.5 * cx, 0.5 + 4.0 * (1 - 0.5 * cx)))
    score = 1.0 if success else 1 / 3
    time_remaining = max(0.1, 60.0 - duration) if success else 0.0
    signals = {
        "u_close": u_c, "u_open": u_o, "motor": u_c - u_o, "s_flexor": np.clip(s_f, 0, 1),
        "s_extensor": np.clip(s_x, 0, 1), "aperture": aperture, "pressure": p_raw,
        "contact_raw": contact_raw, "contact_side": side, "contact_x": cx,
        "tactor_amp": amp, "tactor_hz": hz, "tactor_env": env, "object_pos": pos,
        "object_quat": quat, "plate_force": np.where(pos[:, 2] < rest_z + 0.002, 0.98, 0.0),
        "gaze_on_target": np.ones(n, dtype=bool), "fast_slip": fast, "slow_slip": slow,
    }
    attrs = {"score": score, "time_remaining": time_remaining, "completed": bool(success),
             "duration_s": float(duration)}
    return {"t": t, "signals": signals, "attrs": attrs}


def write_session(path: Path, participant: str, condition: str, seed: int, trials: list[dict],
                  model_xml: str | None = SCENE_XML, committed: bool = True) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as h5:
        meta = h5.create_group("meta")
        meta.attrs.update({"format": "myotact-session-1", "finished": True,
                           "participant": participant, "condition": condition, "seed": seed,
                           "software_version": "0.1.0", "config_toml": CONFIG_TOML,
                           "created": "2026-12-13T20:00:00Z"})
        if model_xml is not None:
            meta.create_dataset("model_xml", data=model_xml)
        cal = h5.create_group("calibration")
        cal.attrs.update({"offset_flexor": -0.011, "offset_extensor": -0.009,
                          "lower_flexor": 0.02, "upper_flexor": 0.21,
                          "lower_extensor": 0.018, "upper_extensor": 0.19})
        grp = h5.create_group("trials")
        for i, tr in enumerate(trials):
            node = grp.create_group(f"{i:03d}")
            node.attrs.update(tr["attrs"])
            if committed:
                node.attrs["_committed"] = True  # as myotact.study's SessionWriter marks it
            node.create_dataset("t", data=tr["t"], compression="gzip")
            for name, data in tr["signals"].items():
                node.create_dataset(name, data=data, compression="gzip")


def make_study(root: Path, *, sessions: dict[str, tuple[str, list[bool]]] | None = None,
               stats: bool = True, seed: int = 7, slip_datasets: bool = True) -> Path:
    """A study folder in ``root``; ``sessions`` maps participant → (condition, successes)."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "sessions").mkdir(exist_ok=True)
    shutil.copy(DATA / "example_study.csv", root / "participants.csv")
    if stats:
        shutil.copy(DATA / "example_stats.json", root / "stats.json")
    if sessions is None:
        sessions = {"T01": ("tactile", [True, False]), "T02": ("tactile", [True]),
                    "S01": ("standard", [True])}
    rng = np.random.default_rng(seed)
    rows = ["participant,condition,trial,score,time_remaining,look_away,exploration_rate,"
            "fast_slip_rate,completed,duration_s"]
    for pid, (cond, successes) in sessions.items():
        trials = [simulate_trial(rng, cond == "tactile", ok) for ok in successes]
        fast_counts = [int(tr["signals"]["fast_slip"].sum()) for tr in trials]
        if not slip_datasets:   # as myotact.study records: no slip datasets, only pressure
            for tr in trials:
                del tr["signals"]["fast_slip"], tr["signals"]["slow_slip"]
        write_session(root / "sessions" / f"{pid}.h5", pid, cond, seed, trials)
        for i, tr in enumerate(trials):
            a = tr["attrs"]
            n_contacts = 4
            fast = fast_counts[i]
            rows.append(f"{pid},{cond},{i},{a['score']:.4f},{a['time_remaining']:.1f},"
                        f"{rng.uniform(0.05, 0.3):.3f},{n_contacts / a['duration_s']:.4f},"
                        f"{fast / a['duration_s']:.4f},{str(a['completed']).lower()},"
                        f"{a['duration_s']:.3f}")
    (root / "trials.csv").write_text("\n".join(rows) + "\n")
    (root / "run.json").write_text(json.dumps({
        "software_version": "0.1.0", "seed": seed, "participants": 16, "trials": 20,
        "workers": 2, "wall_s": 123.4, "simulated_s": 4567.8, "steps": 4567800}))
    return root
