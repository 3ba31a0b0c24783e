"""The closed loop of one trial: participant ↔ BenchDevice ↔ Controller, tick by tick.

    result = run_trial(participant, bench, controller, limit_s=60.0, rng=rng)

Per tick (1 ms): the bench device gives the :class:`~myotact.signals.SensorFrame` (its sEMG is
the participant's synthetic sEMG), ``Controller.step`` returns the command, the command goes to
the bench (motor) and the physics steps; the study's :class:`TrialScorer` follows the object and
ends the trial on success (the experimenter's button). Every policy period (default 10 ms) the
participant perceives — its own arm (``bench.proprioception()``), the tactor command through its
perception model, the incidental cues — and acts: a wrist target for the arm and the intended
muscle activity, turned into the next period's sEMG.

The participant never sees ``bench.truth()``: that is read here for scoring and recording only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from myotact.bench import Bench
from myotact.control import CalibrationError, EnvelopeFilter, TactorSynth, calibrate
from myotact.control.fast import FastController
from myotact.devices.bench import BenchDevice
from myotact.study import fastloop
from myotact.participants import Participant
from myotact.participants.emg import EmgSynth
from myotact.participants.policy import Phase, Proprioception, TaskKnowledge
from myotact.signals import TICK_S
from myotact.study.scoring import ScoringGeometry, TrialScorer

__all__ = ["TrialResult", "run_trial", "task_knowledge", "RECORDED_SIGNALS"]

#: Signals of SYSTEM.md §2 that a trial records (tactor_current and env_* computed after the loop).
RECORDED_SIGNALS = (
    "emg_flexor", "emg_extensor", "env_flexor", "env_extensor", "s_flexor", "s_extensor",
    "u_close", "u_open", "motor", "pressure", "contact_raw", "contact_side", "contact_x",
    "tactor_amp", "tactor_hz", "tactor_env", "tactor_current", "aperture", "object_pos",
    "object_quat", "plate_force", "gaze_on_target",
)


@dataclass
class TrialResult:
    """One trial: outcome, the time series of every §2 signal, and bookkeeping."""

    score: float
    success: bool
    success_time_s: float
    time_remaining: float
    duration_s: float
    steps: int
    t: np.ndarray
    signals: dict
    fast_slips: int = 0
    slow_slips: int = 0
    rezeros: int = 0
    attempts: int = 0
    condition: str = ""
    participant: str = ""
    milestone_times_s: tuple = (math.nan, math.nan, math.nan)
    extra: dict = field(default_factory=dict)

    @property
    def completed(self) -> bool:
        return self.success

    def attrs(self) -> dict:
        """Scalar attributes for the recording (``/trials/NNN``)."""
        return {"score": float(self.score), "time_remaining": float(self.time_remaining),
                "completed": bool(self.success), "duration_s": float(self.duration_s),
                "steps": int(self.steps), "rezeros": int(self.rezeros),
                "attempts": int(self.attempts), "fast_slips": int(self.fast_slips)}


def scoring_geometry(bench, config=None):
    """The study's :class:`ScoringGeometry` of this bench's scene, with the ``[study]``
    tolerances of ``config`` (bins on the force plate, inner sizes = outer − walls)."""
    return ScoringGeometry.from_bench(bench, getattr(config, "study", None))


def task_knowledge(bench):
    """What the participant knows of the task before the trial: the bench's nominal layout."""
    return TaskKnowledge.from_geometry(bench.geometry)


def _proprio(raw, t: float) -> Proprioception:
    """The bench's :class:`~myotact.bench.bench.BenchProprioception` → the participant's
    :class:`Proprioception` (what a person senses of their arm and hand)."""
    return Proprioception(t, raw.wrist_pos, raw.wrist_force_n, raw.finger_speed_m_s,
                          bool(raw.stalled), bool(raw.object_fell))


def calibrate_participant(participant, config, window_s: float | None = None,
                          max_attempts: int = 4):
    """The calibration procedure of paper §II-B-1 on the participant's own synthetic sEMG.

    Returns the :class:`myotact.control.Calibration`; the participant learns it (practice).
    A :class:`CalibrationError` (crosstalk too strong) makes the experimenter re-place the
    electrodes and repeat, up to ``max_attempts`` times; then it is raised.
    """
    w = window_s if window_s is not None else config.calibration.window_s
    for attempt in range(max_attempts):
        rest, flex, ext = participant.calibration_windows(w)
        try:
            cal = calibrate(rest, flex, ext, config)
        except CalibrationError:
            if attempt == max_attempts - 1:
                raise
            participant.reposition_electrodes()   # as an experimenter would
            continue
        participant.learn_calibration(cal)
        return cal


def run_trial(participant, bench, controller, *, limit_s: float = 60.0,
              rng: np.random.Generator, scorer=None, trial_index: int | None = None,
              reset: bool = True, record: bool = True, render_current: bool = True,
              vision: bool = False) -> TrialResult:
    """Run one trial of the reach-to-pick-and-place task in the closed loop.

    ``participant`` is calibrated (:func:`calibrate_participant`) and ``controller`` carries its
    calibration. ``rng`` drives the participant's sensory and motor noise of this trial; the
    same participant state, bench seed and rng give the same trial. The trial ends on success
    (the :class:`TrialScorer`, the experimenter's button) or at ``limit_s``.
    ``vision=True`` is the practice with vision (paper §II-D-2): visually guided reach and
    placement errors, gaze on the hand.
    """

    if not (limit_s > 0 and math.isfinite(limit_s)):
        raise ValueError(f"limit_s = {limit_s!r}: expected a positive number of seconds")
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng: expected a numpy.random.Generator, got {type(rng).__name__}")
    cfg = controller.config
    if reset:
        bench.reset()
    controller.reset()
    if scorer is None:
        scorer = TrialScorer(scoring_geometry(bench, cfg))
    else:
        scorer.reset()
    know = task_knowledge(bench)
    participant.begin_trial(know, rng, trial_index, carrier_hz=cfg.feedback.carrier_hz,
                            vision=vision)
    device = BenchDevice(bench, None)
    policy = participant.policy            # this trial's

    period = max(1, int(round(participant.params.policy.period_s / TICK_S)))
    n_max = int(round(limit_s / TICK_S))
    # per-tick records (rows of one array: the compiled loop writes them all)
    rec = np.zeros((len(fastloop.REC_FIELDS), n_max))
    R = dict(zip(fastloop.REC_FIELDS, rec))
    side = np.zeros(n_max, np.int8)
    gaze = np.ones(n_max, bool)
    fast = np.zeros(n_max, np.int8)
    slow = np.zeros(n_max, np.int8)
    emg_f, emg_x = R["emg_flexor"], R["emg_extensor"]
    amp_a, hz_a, env_a = R["tactor_amp"], R["tactor_hz"], R["tactor_env"]
    rezeros = 0
    phases = []
    gaze_now = True
    k = 0
    success = False
    tick = device.tick
    tap = fastloop.SensorTap(bench)
    rows = np.empty((n_max, tap.n))
    sd = tap.sd
    io, ip, strip = tap.i_opos, tap.i_pressure, tap.strip
    score = 0.0
    r_p, r_c = R["pressure"], R["contact_raw"]
    r_sf, r_sx, r_uc, r_uo, r_m, r_x = (R["s_flexor"], R["s_extensor"], R["u_close"],
                                        R["u_open"], R["motor"], R["contact_x"])
    near = 2.0 / 3.0 - 1e-9
    compiled = (fastloop.AVAILABLE and type(controller) is FastController and bench.compiled)
    if compiled:
        loop = fastloop.CompiledTicks(bench, controller, scorer, rec, side, fast, slow, rows, tap, near)
    # the fused period: percepts in one compiled call, then target, sEMG and ticks in another
    # (taken only where it is what the calls it replaces would do: the participant's and the
    # bench's own methods, not overridden on the class or the instance)
    fused = (compiled and type(getattr(participant, "emg", None)) is EmgSynth
             and getattr(type(participant), "emg_block", None) is Participant.emg_block
             and "emg_block" not in vars(participant)
             and all(getattr(type(bench), m) is getattr(Bench, m) and m not in vars(bench)
                     for m in ("proprioception", "set_wrist_target")))
    synth = participant.emg if fused else None
    while fused and k < n_max:
        t = k * TICK_S
        o = loop.sense(max(0, k - period), k)
        v = o.tolist()
        pr = Proprioception(t, o[4:7].copy(), o[7:10].copy(), v[10], v[11] != 0.0, v[12] != 0.0)
        act = participant.act(pr, v[0], v[1], v[2], v[3], trial_over=False)
        gaze_now = act.gaze_on_target
        phases.append((t, int(policy.phase)))
        rezeros += _rezero(act, controller, emg_f, emg_x, k)
        k0 = k
        k, success = loop.period(k, min(period, n_max - k), act, synth, period)
        gaze[k0:k] = gaze_now
        if success:
            break
    while not fused and k < n_max:
        t = k * TICK_S
        if k % period == 0:
            a_amp, a_hz, e_lo, e_hi = fastloop.tactor_window(rec, max(0, k - period), k)
            pr = _proprio(bench.proprioception(), t)
            act = participant.act(pr, a_amp, a_hz, e_lo, e_hi, trial_over=False)
            bench.set_wrist_target(act.wrist_pos, act.wrist_quat)
            gaze_now = act.gaze_on_target
            phases.append((t, int(policy.phase)))
            rezeros += _rezero(act, controller, emg_f, emg_x, k)
            block = participant.emg_block(period)
            if compiled:                   # the period's ticks in one compiled call
                k0 = k
                k, success = loop.run(k, min(period, n_max - k), block)
                gaze[k0:k] = gaze_now
                if success:
                    break
                continue
            device.push_emg(block)
        frame, cmd = tick(controller)      # read, step, write (one compiled call when it can)
        # recording and scoring (truth: never shown to the participant)
        rows[k] = sd
        emg_f[k] = frame.emg_flexor
        emg_x[k] = frame.emg_extensor
        r_p[k] = frame.pressure
        r_c[k] = frame.contact_raw
        r_sf[k] = cmd.s_flexor
        r_sx[k] = cmd.s_extensor
        r_uc[k] = cmd.u_close
        r_uo[k] = cmd.u_open
        r_m[k] = cmd.motor
        side[k] = cmd.contact_side
        r_x[k] = cmd.contact_x
        amp_a[k] = cmd.tactor_amp
        hz_a[k] = cmd.tactor_hz
        env_a[k] = cmd.tactor_env
        fast[k] = cmd.fast_slip
        slow[k] = cmd.slow_slip
        gaze[k] = gaze_now
        k += 1
        # the score can change only while the object is held, or once it is near the end bin
        tot = 0.0                          # summed in site order, as the compiled loop does
        for f_i in sd[strip].tolist():
            tot += f_i
        hand_open = sd[ip] + tot < 0.3
        if score > near or not hand_open:
            score, success = scorer.update(t, sd[io:io + 3], hand_open, sd[io + 3:io + 7])
            if success:
                break
    if compiled:
        loop.finish()
    res = scorer.result
    participant.end_trial(success=bool(res.success))
    n = k
    tt = np.arange(n) * TICK_S
    signals = {}
    if record:
        signals = {name: a[:n].copy() for name, a in R.items()}
        signals["contact_side"] = side[:n].copy()
        signals["gaze_on_target"] = gaze[:n].copy()
        signals["object_pos"] = rows[:n, io:io + 3].copy()
        signals["object_quat"] = rows[:n, io + 3:io + 7].copy()
        signals["aperture"] = np.linalg.norm(rows[:n, tap.i_ftip:tap.i_ftip + 3]
                                             - rows[:n, tap.i_ttip:tap.i_ttip + 3], axis=1)
        signals["plate_force"] = rows[:n, tap.i_pfz] - tap.tare_z
        env = EnvelopeFilter(cfg).process(np.column_stack((emg_f[:n], emg_x[:n])))
        signals["env_flexor"] = env[:, 0]
        signals["env_extensor"] = env[:, 1]
        if render_current and np.any(amp_a[:n] > 0):
            signals["tactor_current"] = TactorSynth(cfg, render_hz=1000.0).render(
                amp_a[:n], hz_a[:n], env_a[:n])
        else:
            signals["tactor_current"] = np.zeros(n)
    dur = n * TICK_S
    tr_s = res.time_remaining(limit_s, getattr(cfg.study, "success_floor_s", 0.1))
    return TrialResult(
        score=float(res.score), success=bool(res.success),
        success_time_s=float(res.success_time_s), time_remaining=float(tr_s),
        duration_s=dur if res.success else float(limit_s), steps=n, t=tt, signals=signals,
        fast_slips=int(fast[:n].sum()), slow_slips=int(slow[:n].sum()), rezeros=rezeros,
        attempts=int(participant.policy.n_attempts), condition=controller.condition.name,
        participant=participant.id, milestone_times_s=tuple(res.milestone_times_s),
        extra={"look_away": float(1.0 - gaze[:n].mean()) if n else math.nan,
               "phases": _transitions(phases),
               "events": list(participant.policy.events),
               "grasps": list(participant.policy.grasps),
               "exploration_s": _exploration_s(phases, period * TICK_S)})


def _rezero(act, controller, emg_f, emg_x, k: int) -> int:
    """The participant asked to re-zero (at the re-zero position, relaxed): the controller's
    offsets from the envelopes of the last second of a 2 s window of the recorded sEMG. 1 when
    done, else 0."""
    if not (act.rezero and k >= 2000):
        return 0
    env = EnvelopeFilter(controller.config).process(np.column_stack(
        (emg_f[k - 2000:k], emg_x[k - 2000:k])))[1000:]
    controller.rezero(env)
    return 1


def _exploration_s(phases, period_s: float) -> float:
    """Time the participant spent reaching, approaching, closing and backing off (searching for
    a grasp), s."""
    explore = {int(Phase.REACH), int(Phase.APPROACH), int(Phase.CLOSE), int(Phase.BACKOFF),
               int(Phase.PROBE), int(Phase.ADJUST), int(Phase.SWEEP)}
    return float(sum(period_s for _, ph in phases if ph in explore))


def _transitions(phases):
    """(t, phase) at each change of the policy's phase."""
    out = []
    for t, ph in phases:
        if not out or out[-1][1] != ph:
            out.append((t, ph))
    return out
