"""Import of real sessions recorded with LabRecorder (XDF) into session recordings and metrics.

A LabRecorder file of a session holds the LSL streams of ``myotact run`` (SYSTEM.md §8) plus the
lab's eye tracker and, optionally, motion capture. Streams are found by the names of the
``[study] xdf_*`` config keys, else by their LSL type:

=============  ====================  ==========  =============================================
config key     default name          type        channels
=============  ====================  ==========  =============================================
xdf_emg        myotact.emg           EMG         flexor, extensor (raw or envelopes)
xdf_pressure   myotact.pressure      Pressure    volts
xdf_contact    myotact.contact       Contact     volts
xdf_motor      myotact.motor         Motor       u_close, u_open, motor
xdf_markers    myotact.markers       Markers     strings (required)
xdf_gaze       myotact.gaze          Gaze        1 = gaze inside the wall target's AOI
xdf_mocap      myotact.mocap         Mocap       object x, y, z (m)
=============  ====================  ==========  =============================================

Trials are delimited by markers ``trial_start [N]`` and ``trial_end [N] [key=value ...]`` (also
``trial start``/``trial end``, any case). ``trial_end`` may carry the experimenter's scoring,
``score=0.667`` and ``success=1``; without it the trial is scored from motion capture with
:func:`myotact.study.scoring.score_trajectory` (hand open = no contact and pressure below
``p_grasp_v``); without either the score is missing. A successful trial's duration is the time
from ``trial_start`` to ``trial_end`` (the experimenter's button).

Every stream is put on the 1 kHz trial clock (t = 0 at ``trial_start``) by holding its last
sample (zero-order hold; NaN before its first). ``contact_side``/``contact_x`` are decoded from
``contact_raw`` by the controller's ``ContactDecoder`` (SYSTEM.md §9 step 2). A stream that is
absent makes its sensor count as failed, so its metrics are missing.
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Iterable

import numpy as np

from myotact.config import Config
from myotact.signals import TICK_S, ContactSide
from myotact.study.recording import SessionWriter
from myotact.study.scoring import ScoringGeometry, score_trajectory, time_remaining

__all__ = ["XdfImportError", "find_streams", "import_xdf", "xdf_trials", "STREAM_TYPES"]

#: LSL stream type used when no stream carries the configured name.
STREAM_TYPES = {"emg": "EMG", "pressure": "Pressure", "contact": "Contact", "motor": "Motor",
                "markers": "Markers", "gaze": "Gaze", "mocap": "Mocap"}
_CHANNELS = {"emg": 2, "pressure": 1, "contact": 1, "motor": 3, "markers": 1, "gaze": 1,
             "mocap": 3}
_MARKER = re.compile(r"^\s*trial[ _-]?(start|end)\b\s*(\d+)?\s*(.*)$", re.IGNORECASE)


class XdfImportError(ValueError):
    """An XDF file cannot be imported; the message names the file and what is wrong."""


def _info(stream: dict, key: str) -> str:
    v = stream["info"].get(key, [""])
    return str(v[0]) if isinstance(v, list) and v else str(v)


def find_streams(streams: list[dict], config: Config, source: str = "XDF") -> dict[str, dict]:
    """Map our stream roles to pyxdf streams: by configured name, else by type."""
    sc = config.study
    out = {}
    for role, typ in STREAM_TYPES.items():
        name = getattr(sc, f"xdf_{role}")
        hit = [s for s in streams if _info(s, "name") == name]
        if not hit:
            hit = [s for s in streams if _info(s, "type").lower() == typ.lower()]
        if len(hit) > 1:
            raise XdfImportError(f"{source}: {len(hit)} streams match {role} (name {name!r} or "
                                 f"type {typ!r}); name one in [study] xdf_{role}")
        if hit:
            s = hit[0]
            n = int(_info(s, "channel_count") or 0)
            if n < _CHANNELS[role]:
                raise XdfImportError(f"{source}: stream {_info(s, 'name')!r} ({role}) has {n} "
                                     f"channel(s), expected {_CHANNELS[role]}")
            out[role] = s
    if "markers" not in out:
        raise XdfImportError(f"{source}: no marker stream (name {sc.xdf_markers!r} or type "
                             "'Markers'): the trials cannot be found")
    return out


def _parse_markers(stream: dict, source: str) -> list[dict]:
    stamps = np.asarray(stream["time_stamps"], dtype=float)
    values = stream["time_series"]
    trials: list[dict] = []
    open_trial: dict | None = None
    for ts, v in zip(stamps, values):
        text = v[0] if isinstance(v, (list, tuple, np.ndarray)) else v
        m = _MARKER.match(str(text))
        if not m:
            continue                          # slip, re-zero, watchdog ... markers
        kind, num, rest = m.group(1).lower(), m.group(2), m.group(3)
        if kind == "start":
            if open_trial is not None:
                raise XdfImportError(f"{source}: marker {text!r} at {ts:.3f} s: trial "
                                     f"{open_trial['index']} was not ended")
            idx = int(num) if num else len(trials) + 1
            open_trial = {"index": idx, "start": float(ts)}
        else:
            if open_trial is None:
                raise XdfImportError(f"{source}: marker {text!r} at {ts:.3f} s without a "
                                     "trial_start")
            if num and int(num) != open_trial["index"]:
                raise XdfImportError(f"{source}: marker {text!r} ends trial {num}, but trial "
                                     f"{open_trial['index']} is running")
            kv = dict(re.findall(r"(\w+)\s*=\s*([^\s,;]+)", rest))
            open_trial["end"] = float(ts)
            open_trial["fields"] = kv
            trials.append(open_trial)
            open_trial = None
    return trials


def _hold(stream: dict | None, t_abs: np.ndarray, channels: int) -> np.ndarray | None:
    """Zero-order hold of a stream's samples on the times t_abs, shape (n, channels)."""
    if stream is None:
        return None
    ts = np.asarray(stream["time_stamps"], dtype=float)
    x = np.asarray(stream["time_series"], dtype=float)
    if ts.size == 0:
        return None
    x = x.reshape(ts.size, -1)[:, :channels]
    order = np.argsort(ts, kind="stable")
    ts, x = ts[order], x[order]
    k = np.searchsorted(ts, t_abs + 1e-9, side="right") - 1
    out = x[np.clip(k, 0, None)].copy()
    out[k < 0] = np.nan
    return out


def _decode_contact(v: np.ndarray, config: Config) -> tuple[np.ndarray, np.ndarray]:
    """SYSTEM.md §9 step 2, by the controller's own (stateless) decoder, sample by sample."""
    from myotact.control import ContactDecoder
    step = ContactDecoder(config.contact).step
    side = np.empty(v.shape, dtype=np.int8)
    x = np.empty(v.shape)
    for k, vk in enumerate(v.tolist()):
        side[k], x[k] = step(vk)          # NaN: not ≥ threshold → no contact
    return side, x


def xdf_trials(path: str | Path, config: Config | None = None,
               geometry: ScoringGeometry | None = None) -> tuple[list[tuple[int, dict, dict]], set]:
    """Read an XDF file: ([(trial number, attrs, signals incl. t), ...], failed sensors)."""
    import pyxdf

    cfg = config if config is not None else Config.default()
    path = Path(path)
    if not path.exists():
        raise XdfImportError(f"{path}: no such XDF file")
    try:
        streams, _ = pyxdf.load_xdf(str(path))
    except Exception as exc:  # pyxdf raises IOError/struct.error/ParseError on foreign files
        raise XdfImportError(f"{path}: not a readable XDF file: {exc}") from None
    found = find_streams(streams, cfg, str(path))
    failed = {sensor for sensor, role in (("pressure", "pressure"), ("contact", "contact"),
                                          ("gaze", "gaze")) if role not in found}
    marks = _parse_markers(found["markers"], str(path))
    if not marks:
        raise XdfImportError(f"{path}: the marker stream has no trial_start/trial_end pair")
    geo = (geometry or ScoringGeometry()).with_tolerances(cfg)
    limit = cfg.study.limit_s
    out = []
    for m in marks:
        n = max(1, int(round((m["end"] - m["start"]) / TICK_S)))
        t = np.arange(n) * TICK_S
        ta = m["start"] + t
        sig: dict[str, np.ndarray] = {}
        emg = _hold(found.get("emg"), ta, 2)
        if emg is not None:
            a, b = ("emg_flexor", "emg_extensor") if cfg.emg.envelope else \
                ("env_flexor", "env_extensor")
            sig[a], sig[b] = emg[:, 0], emg[:, 1]
        p = _hold(found.get("pressure"), ta, 1)
        if p is not None:
            sig["pressure"] = p[:, 0]
        c = _hold(found.get("contact"), ta, 1)
        if c is not None:
            sig["contact_raw"] = c[:, 0]
            sig["contact_side"], sig["contact_x"] = _decode_contact(c[:, 0], cfg)
        mo = _hold(found.get("motor"), ta, 3)
        if mo is not None:
            sig["u_close"], sig["u_open"], sig["motor"] = mo[:, 0], mo[:, 1], mo[:, 2]
        g = _hold(found.get("gaze"), ta, 1)
        if g is not None:
            sig["gaze_on_target"] = np.nan_to_num(g[:, 0]) > 0.5
        pos = _hold(found.get("mocap"), ta, 3)
        if pos is not None:
            sig["object_pos"] = pos

        fields = m["fields"]
        score, success = math.nan, False
        if "score" in fields:
            try:
                score = float(fields["score"])
            except ValueError:
                raise XdfImportError(f"{path}: trial {m['index']}: score={fields['score']!r} is "
                                     "not a number") from None
            success = fields.get("success", "1" if score >= 1.0 else "0").lower() in \
                ("1", "true", "yes")
        elif "success" in fields:
            success = fields["success"].lower() in ("1", "true", "yes")
            score = 1.0 if success else math.nan
        elif pos is not None:
            side = sig.get("contact_side")
            held = np.zeros(n, bool)
            if side is not None:
                held |= side != int(ContactSide.NONE)
            if "pressure" in sig:
                held |= np.nan_to_num(sig["pressure"]) >= cfg.reflex.p_grasp_v
            res = score_trajectory(t, pos, ~held, geo)
            score, success = res.score, res.success
        duration = float(m["end"] - m["start"])
        attrs = {"score": score, "completed": bool(success),
                 "time_remaining": time_remaining(duration if success else None, limit,
                                                  cfg.study.success_floor_s),
                 "duration_s": duration, "xdf_start_s": m["start"]}
        out.append((m["index"], attrs, {"t": t, **sig}))
    return out, failed


def import_xdf(xdf_path: str | Path, out_path: str | Path, participant: str, condition: str,
               config: Config | None = None, *, seed: int = 0,
               failed_sensors: Iterable[str] = ()) -> Path:
    """Convert a LabRecorder XDF session into a session recording (HDF5, SYSTEM.md §9).

    Streams absent from the file are recorded as failed sensors (their metrics are missing);
    ``failed_sensors`` adds more (e.g. a pressure sensor known to be broken).
    """
    cfg = config if config is not None else Config.default()
    trials, failed = xdf_trials(xdf_path, cfg)
    w = SessionWriter(out_path, participant, condition, seed, cfg,
                      failed_sensors=failed | set(failed_sensors))
    cal = cfg.calibration
    w.write_calibration({k: getattr(cal, k) for k in cal.__dataclass_fields__})
    for index, attrs, sig in trials:
        t = sig.pop("t")
        w.write_trial(index, attrs, sig, t)
    w.close()
    return Path(out_path)
