"""The bench: the MuJoCo scene of hand, fabric sensors, cylinder, bins and force plate.

    bench = Bench(Config.default(), seed=1)
    bench.reset()                                  # object upright in the start bin, hand open
    bench.set_wrist_target(pos, quat)              # the participant's arm (soft weld)
    bench.set_motor(0.5)                           # net motor command, −1 (open) .. 1 (close)
    bench.step()                                   # 1 ms
    pressure_v, contact_v = bench.sensor_volts()   # what the controller sees
    bench.truth()                                  # motion capture, force plate (recording/scoring)
    bench.proprioception()                         # what a person senses of own arm and hand

The per-tick path (``set_motor``, ``step``, ``sensor_volts``, ``set_wrist_target``) reads touch
sensors declared in the model (``sensordata``) and does a few float operations; nothing scans
contacts in Python. By default its float work runs compiled (:mod:`myotact.bench.fast`, numba:
the same operations in the same order); ``Bench(..., compiled=False)`` runs the readable Python
methods of this class, the reference the compiled path is tested against tick by tick.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from myotact.bench import fast as _fast
from myotact.bench import geometry as geo
from myotact.bench.handgen import HandShape, finger_polyline, strip_axis, strip_site_table
from myotact.bench.scene import build_spec, motor_constants
from myotact.bench.sensors import FabricStack, strip_s
from myotact.config import Config
from myotact.signals import ContactSide

__all__ = ["Bench", "Truth", "BenchProprioception", "TrueContact", "BenchError"]

_NOISE_BLOCK = 4096
_EQ = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
_WARNING_NAMES = tuple(sorted((n for n in dir(mujoco.mjtWarning) if n.startswith("mjWARN_")),
                              key=lambda n: int(getattr(mujoco.mjtWarning, n))))


class BenchError(RuntimeError):
    """The simulation became invalid (non-finite state) or was given an invalid input."""


@dataclass(slots=True)
class Truth:
    """Ground truth of one instant: motion capture and force plate (recording and scoring only)."""

    t: float
    object_pos: np.ndarray        # m, world
    object_quat: np.ndarray       # w, x, y, z
    aperture_m: float             # fingertip to thumb tip
    plate_force_n: float          # vertical force on the force plate, tared (+ = pushing down)
    load_cells_n: np.ndarray      # the four load cells (tared), N; order load_cell_1..4
    pressure_force_n: float       # normal force on the thumb pressure pad
    strip_force_n: float          # total normal force on the contact-location strip
    strip_s: float                # force-weighted strip coordinate (nan without contact)
    palmar_force_n: float
    dorsal_force_n: float
    finger_angle_rad: float
    motor_torque_nm: float


@dataclass(slots=True)
class BenchProprioception:
    """What a person senses of their own arm and hand (no object state)."""

    t: float
    wrist_pos: np.ndarray         # actual wrist (hand body origin) position, m
    wrist_quat: np.ndarray
    wrist_force_n: np.ndarray     # force the hand exerts on the arm through the wrist, N (world)
    finger_speed_m_s: float       # fingertip speed, + closing (the motor's sound)
    motor_sound: float            # |finger speed| / speed at full command, 0..1
    stalled: bool                 # motor driven, fingers (almost) not moving
    object_fell: bool = False     # the object's clatter on the floor (it fell off the table)


@dataclass(frozen=True, slots=True)
class TrueContact:
    """One contact on the hand, from MuJoCo's contact list (diagnostics and tests)."""

    hand_geom: str
    other_geom: str
    pos: np.ndarray               # world, m
    normal_force_n: float
    side: ContactSide             # for finger contacts: palmar or dorsal; NONE elsewhere
    x: float                      # strip x (0 proximal .. 1 distal) for finger contacts, else nan


class Bench:
    """The simulated bench; deterministic for a seed (noise and object placement).

    ``compiled`` (default True) runs the per-tick sensor model, motor rules and the arm's force
    limit as numba kernels (:mod:`myotact.bench.fast`); False runs the Python reference. Both
    give the same volts, motor set-points, mocap targets and physics.
    """

    def __init__(self, config: Config | None = None, seed: int = 0, *,
                 compiled: bool = True) -> None:
        self.config = Config.default() if config is None else config
        cfg = self.config.bench
        if not cfg.adc_lo_v < cfg.adc_hi_v:
            raise ValueError(f"[bench] adc_lo_v = {cfg.adc_lo_v} must be below adc_hi_v = "
                             f"{cfg.adc_hi_v}")
        self.seed = seed
        self._rng = np.random.default_rng(seed)
        shape = HandShape()
        _, u, self.finger_length_m = strip_axis(shape)
        self._strip_u = np.array([u[0], u[1], 0.0])
        self._finger_pts = np.array(finger_polyline(shape))
        self.spec = build_spec(cfg, finger_length_m=self.finger_length_m)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._mc = motor_constants(cfg, self.finger_length_m)
        self._omega_max = self._mc["omega_max"]
        self._travel = cfg.stall_travel_rad
        self._prop_grip = cfg.proportional_grip
        self._act_prev = 0.0
        self._wf_max = cfg.wrist_force_max_n
        self._wd_lim = math.inf      # the target's allowed lead over the hand (force limit), m

        def adr(name: str) -> int:
            return int(m.sensor_adr[m.sensor(name).id])

        self._i_pressure = adr("thumb_pressure")
        table = strip_site_table(shape)
        names = list(table)
        i0 = adr(names[0])
        if [adr(n) for n in names] != list(range(i0, i0 + len(names))):
            raise BenchError("strip touch sensors are not contiguous in sensordata")
        self._strip = slice(i0, i0 + len(names))
        s_tip = self.config.contact.s_tip
        self._strip_side = np.array([1 if table[n][0] == "palmar" else 2 for n in names])
        self._strip_x = np.array([table[n][1] for n in names])
        self._strip_coord = np.array([strip_s(table[n][0], table[n][1], s_tip) for n in names])
        self._n_palmar = int(np.sum(self._strip_side == 1))
        self._i_fcontact = adr("finger_contact")
        self._i_fangle = adr("finger_angle")
        self._i_fspeed = adr("finger_speed")
        self._i_torque = adr("motor_torque")
        self._i_ftip = adr("finger_tip_pos")
        self._i_ttip = adr("thumb_tip_pos")
        self._i_wpos = adr("wrist_pos")
        self._i_wquat = adr("wrist_quat")
        self._i_pforce = adr("plate_force")
        self._i_ptorque = adr("plate_torque")
        self._i_opos = adr("object_pos")
        self._i_oquat = adr("object_quat")
        self._qadr_finger = int(m.jnt_qposadr[m.joint("finger_hinge").id])
        self._qadr_thumb = int(m.jnt_qposadr[m.joint("thumb_hinge").id])
        self._qadr_hand = int(m.jnt_qposadr[m.joint("hand_free").id])
        self._qadr_obj = int(m.jnt_qposadr[m.joint("cylinder_free").id])
        self._vadr_obj = int(m.jnt_dofadr[m.joint("cylinder_free").id])
        self._weld_id = int(m.equality("wrist_weld").id)
        self._finger_body = int(m.body("finger").id)
        self._hand_body = int(m.body("hand").id)
        self._object_body = int(m.geom_bodyid[m.geom("cylinder").id])
        self._hand_bodies = {int(m.body(b).id) for b in ("hand", "finger", "thumb")}
        self._plate_cells = np.array([m.geom(f"load_cell_{i}").pos[:2] for i in range(1, 5)]) \
            - m.body("force_plate").pos[:2]
        self.geometry = self._make_geometry()
        # the object is heard hitting the floor once it is this far below the table top (a
        # 100 g aluminium cylinder falling 75 cm: a loud clatter, the only cue it is gone)
        self._floor_sound_z = float(self.geometry.table_top_z) - 0.2
        # sensor model constants, as Python floats for the per-tick path
        self._sup = cfg.supply_v
        self._rref = cfg.r_ref_ohm
        self._ropen = cfg.r_open_ohm
        self._r1n = cfg.r_1n_ohm
        self._alpha = cfg.pressure_alpha
        # below this force R_s(F) is the open-circuit resistance
        self._f_open = (cfg.r_1n_ohm / cfg.r_open_ohm) ** (1.0 / cfg.pressure_alpha)
        self._pn = cfg.pressure_noise_v
        # the fabric's response: loading and unloading lags, hysteresis (play), creep
        self._fabric = FabricStack(tau_rise_s=cfg.pressure_tau_s,
                                   tau_fall_s=cfg.pressure_tau_fall_s,
                                   hysteresis=cfg.pressure_hysteresis,
                                   creep_per_decade=cfg.pressure_creep_per_decade,
                                   creep_t0_s=cfg.pressure_creep_t0_s, f_open_n=self._f_open)
        self._fabric_step = self._fabric.step
        self._cn = cfg.contact_noise_v
        self._fmin = max(cfg.strip_min_force_n, 1e-9)
        self._vlo = self.config.contact.v_lo
        self._vspan = self.config.contact.v_hi - self.config.contact.v_lo
        self._alo, self._ahi = cfg.adc_lo_v, cfg.adc_hi_v
        self._astep = (cfg.adc_hi_v - cfg.adc_lo_v) / ((1 << cfg.adc_bits) - 1) \
            if cfg.adc_bits > 0 else 0.0
        self._pfail, self._cfail = cfg.pressure_failed, cfg.contact_failed
        self._noise: list = []
        self._noise_a = np.zeros(2 * _NOISE_BLOCK)
        self._k = _NOISE_BLOCK
        self._sd = self.data.sensordata
        self._vmax = cfg.finger_speed_m_s
        self._strip_coords = self._strip_coord.tolist()
        self._mocap_pos = self.data.mocap_pos[0]
        # the MuJoCo arrays the compiled path writes (views of mjData: stable for its life)
        self._mocap = self.data.mocap_pos
        self._ctrl, self._act, self._qpos = self.data.ctrl, self.data.act, self.data.qpos
        self._mocap_quat = self.data.mocap_quat[0]
        self._motor = 0.0
        self._renderers: dict = {}
        tf, tt = self._measure_tare()
        self._tare_fz, self._tare_mx, self._tare_my = float(tf[2]), float(tt[0]), float(tt[1])
        # strip: rows total force, force moment along s, palmar force
        self._truth_mat = np.vstack([np.ones_like(self._strip_coord), self._strip_coord,
                                     (self._strip_side == 1).astype(float)])
        # load cells of a rigid plate on four symmetric supports (x_i = ±a, y_i = ±b):
        # F_i = Fz/4 + Mx·y_i/(4b²) − My·x_i/(4a²)  (Mx = Σ y_i F_i, My = −Σ x_i F_i)
        cx, cy = self._plate_cells[:, 0], self._plate_cells[:, 1]
        self._cell_mat = np.column_stack([np.full(4, 0.25), cy / (4 * cy[0] ** 2),
                                          -cx / (4 * cx[0] ** 2)])
        self._K, self._J = self._kernel_arrays()
        self.compiled = bool(compiled)
        if self.compiled:        # the compiled per-tick methods shadow the reference ones
            self.sensor_volts = self._sensor_volts_compiled
            self.set_motor = self._set_motor_compiled
            self._limit_and_set_target = self._limit_and_set_target_compiled
        self.reset()

    # ------------------------------------------------------------------------------------
    def _kernel_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The compiled path's constants and state (layout: :mod:`myotact.bench.fast`)."""
        F = _fast
        n = len(self._strip_coord)
        K = np.zeros(F.K_SIZE(n))
        fab = self._fabric
        K[[F.SUP, F.RREF, F.ROPEN, F.R1N, F.ALPHA, F.F_OPEN, F.PN, F.CN, F.FMIN, F.VLO, F.VSPAN,
           F.ALO, F.AHI, F.ASTEP]] = (self._sup, self._rref, self._ropen, self._r1n, self._alpha,
                                      self._f_open, self._pn, self._cn, self._fmin, self._vlo,
                                      self._vspan, self._alo, self._ahi, self._astep)
        K[[F.TAU_RISE, F.TAU_FALL, F.PLAY, F.CREEP, F.CREEP_T0]] = (
            fab.tau_rise_s, fab.tau_fall_s, fab.play, fab.creep, fab.creep_t0_s)
        if fab.f_open_n != self._f_open:
            raise BenchError("the fabric stack's open-circuit force differs from the divider's")
        K[[F.OMEGA_MAX, F.TRAVEL, F.WF_MAX]] = (self._omega_max, self._travel, self._wf_max)
        K[[F.FINGER_LEN, F.VMAX, F.FLOOR_SOUND_Z]] = (self.finger_length_m, self._vmax,
                                                      self._floor_sound_z)
        K[F.STRIP_COORD:F.STRIP_COORD + n] = self._strip_coord
        J = np.zeros(F.J_SIZE, dtype=np.int64)
        J[[F.I_PRESSURE, F.STRIP0, F.NSTRIP, F.I_FCONTACT, F.PFAIL, F.CFAIL, F.QADR_FINGER,
           F.PROP_GRIP, F.I_WPOS, F.WELD_ID, F.WELD_ROW, F.EQ_TYPE, F.I_FSPEED, F.I_OBJ_Z]] = (
            self._i_pressure, self._strip.start, n, self._i_fcontact, bool(self._pfail),
            bool(self._cfail), self._qadr_finger, bool(self._prop_grip), self._i_wpos,
            self._weld_id, 0, _EQ, self._i_fspeed, self._i_opos + 2)
        return K, J

    def _load_kernel_state(self, *, motor: bool) -> None:
        """The compiled path's fabric and arm-limit state (and with ``motor`` the motor's) from
        the reference's, just reset (reset, set_state)."""
        F, K, fab = _fast, self._K, self._fabric
        K[[F.FAB_X, F.FAB_Y, F.FAB_OUT, F.FAB_SINCE, F.FAB_T]] = (fab._x, fab._y, fab._out,
                                                                   fab._since, fab._t)
        K[F.WD_LIM] = self._wd_lim
        if motor:
            K[[F.MOTOR, F.ACT_PREV]] = (self._motor, self._act_prev)

    @property
    def _weld_row(self) -> int:
        """Cached index of the weld's first constraint row (shared by both paths)."""
        return int(self._J[_fast.WELD_ROW])

    @_weld_row.setter
    def _weld_row(self, row: int) -> None:
        self._J[_fast.WELD_ROW] = row

    def _make_geometry(self) -> geo.Geometry:
        return geo.nominal_geometry(closing_speed_m_s=self.config.bench.finger_speed_m_s,
                                    object_mass_kg=self.config.bench.object_mass_kg)

    def _measure_tare(self):
        """Force plate reading with nothing on it (plate and bins only)."""
        m = self.model
        d = mujoco.MjData(m)
        d.qpos[self._qadr_obj:self._qadr_obj + 3] = (1.5, 1.5, 0.2)   # object far away
        d.qpos[self._qadr_hand:self._qadr_hand + 3] = (-1.5, 1.5, 1.5)
        d.mocap_pos[0] = (-1.5, 1.5, 1.5)
        mujoco.mj_forward(m, d)
        sd = d.sensordata
        return (sd[self._i_pforce:self._i_pforce + 3].copy(),
                sd[self._i_ptorque:self._i_ptorque + 3].copy())

    # -- the API --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    def reset(self, seed: int | None = None) -> None:
        """Object upright in the start bin (placement jitter from the seed), hand open at home.

        With ``seed`` the bench's generator is re-seeded first (a trial that can be re-run
        alone: the same seed gives the same placement and sensor noise); without, the stream
        continues.
        """
        if seed is not None:
            self.seed = seed
            self._rng = np.random.default_rng(seed)
            self._k = _NOISE_BLOCK
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        g = self.geometry
        jit = self.config.bench.object_jitter_m
        dxy = self._rng.normal(0.0, jit, 2) if jit > 0 else np.zeros(2)
        r = float(np.hypot(*dxy))
        if r > 0.005:                      # the object stands free in the bin (6 mm play)
            dxy *= 0.005 / r
        obj = g.object_start_pos + np.array([dxy[0], dxy[1], 0.0])
        d.qpos[self._qadr_obj:self._qadr_obj + 3] = obj
        d.qpos[self._qadr_obj + 3:self._qadr_obj + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qpos[self._qadr_hand:self._qadr_hand + 3] = g.home_pos
        d.qpos[self._qadr_hand + 3:self._qadr_hand + 7] = g.hand_quat
        d.mocap_pos[0] = g.home_pos
        d.mocap_quat[0] = g.hand_quat
        d.ctrl[:] = 0.0
        d.act[:] = 0.0
        self._motor = 0.0
        self._act_prev = 0.0
        self._wd_lim = math.inf
        mujoco.mj_forward(m, d)
        # let the object settle on the bin floor, then start the clock
        mujoco.mj_step(m, d, 200)
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self._fabric.settle(float(self._sd[self._i_pressure]), 0.0)
        self._load_kernel_state(motor=True)

    def set_wrist_target(self, pos, quat=None) -> None:
        """Move the arm: target pose of the wrist (m, world; quaternion w, x, y, z).

        The hand follows through a soft weld. Move it smoothly (a person's arm does): a jump of
        centimetres in one tick flings whatever the hand touches.
        """
        if type(pos) is np.ndarray:        # Python floats: the same values, cheaper arithmetic
            pos = pos.tolist()
        p0, p1, p2 = pos
        if not (-10.0 < p0 < 10.0 and -10.0 < p1 < 10.0 and -10.0 < p2 < 10.0):
            raise ValueError(f"wrist target position {pos!r}: expected 3 finite numbers (m) "
                             "within 10 m of the bench")
        if self._wf_max > 0.0:
            self._limit_and_set_target(p0, p1, p2)
        else:
            mp = self._mocap_pos
            mp[0] = p0
            mp[1] = p1
            mp[2] = p2
        if quat is not None:
            w, x, y, z = quat.tolist() if type(quat) is np.ndarray else quat
            n = math.sqrt(w * w + x * x + y * y + z * z)
            if not (n > 1e-9 and math.isfinite(n)):
                raise ValueError(f"wrist target quaternion {quat!r}: expected a finite non-zero "
                                 "quaternion (w, x, y, z)")
            mq = self._mocap_quat
            mq[0] = w / n
            mq[1] = x / n
            mq[2] = y / n
            mq[3] = z / n

    def _limit_and_set_target(self, p0: float, p1: float, p2: float) -> None:
        """The target position through the arm's force limit into the mocap body."""
        mp = self._mocap_pos
        mp[0], mp[1], mp[2] = self._limit_wrist_lead(p0, p1, p2)

    def _limit_and_set_target_compiled(self, p0: float, p1: float, p2: float) -> None:
        """:meth:`_limit_and_set_target` compiled (``fast.wrist_free``, ``fast.wrist_limited``)."""
        K, J, mocap = self._K, self._J, self._mocap
        if not _fast.wrist_free(p0, p1, p2, self._sd, mocap, K, J):
            d = self.data
            _fast.wrist_limited(p0, p1, p2, self._sd, mocap, d.efc_force, d.efc_id,
                                d.efc_type, d.nefc, K, J)

    def _limit_wrist_lead(self, p0: float, p1: float, p2: float) -> tuple:
        """The arm's force limit: where the weld pulls the hand with more than
        ``wrist_force_max_n`` (the hand is blocked by a bin, the plate, the object), the target's
        lead over the hand shrinks in proportion (the arm yields); it grows back by 5 % a tick
        once the force is below the limit. Free motion (lead < 2 mm) costs one distance."""
        i = self._i_wpos
        h0, h1, h2 = self._sd[i:i + 3].tolist()
        d0, d1, d2 = p0 - h0, p1 - h1, p2 - h2
        dd = d0 * d0 + d1 * d1 + d2 * d2
        lim = self._wd_lim
        if dd < 4e-6 and lim == math.inf:
            return p0, p1, p2
        d = self.data
        j = self._weld_row
        if j + 3 <= d.nefc and d.efc_id[j] == self._weld_id and d.efc_type[j] == _EQ:
            f0, f1, f2 = d.efc_force[j:j + 3].tolist()
        else:
            f0, f1, f2 = self.wrist_force().tolist()
        ff = f0 * f0 + f1 * f1 + f2 * f2
        fmax = self._wf_max
        if ff > fmax * fmax:
            mp = self._mocap_pos
            e0, e1, e2 = mp[0] - h0, mp[1] - h1, mp[2] - h2
            lead = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)    # what gave that force
            lim = max(1e-4, lead * fmax / math.sqrt(ff))
        elif lim != math.inf:
            lim *= 1.05
            if lim > 0.05:
                lim = math.inf
        else:
            return p0, p1, p2
        self._wd_lim = lim
        dist = math.sqrt(dd)
        if dist > lim:
            k = lim / dist
            return h0 + d0 * k, h1 + d1 * k, h2 + d2 * k
        return p0, p1, p2

    def set_motor(self, motor: float) -> None:
        """Net motor command, −1 (open at full speed) .. 1 (close at full speed); NaN → 0.

        The motor drives the set-point of the finger at ``motor × omega_max``; against an
        object the set-point leads the finger by at most ``stall_travel_rad`` (the motor stalls
        at its maximum torque rather than winding up), and at zero command the gearbox holds.
        The lead is the elastic deflection of gear, fingers and pads: reversing unloads it at the
        commanded speed before the fingers move.
        """
        if not motor == motor:       # NaN: the safe state
            motor = 0.0
        elif motor > 1.0:
            motor = 1.0
        elif motor < -1.0:
            motor = -1.0
        self._motor = motor
        d = self.data
        d.ctrl[0] = motor * self._omega_max
        if motor > 0.0:                    # stalled: no wind-up beyond the stall torque
            q = d.qpos[self._qadr_finger]
            if self._prop_grip:
                # the motor stalls at a torque ∝ command; a lead already above that (a harder
                # squeeze before) is held by the self-locking gear, neither raised nor lowered
                cap = q + self._travel * motor
                a = d.act[0]
                if a > cap:
                    d.act[0] = max(cap, min(a, self._act_prev))
            elif d.act[0] > q + self._travel:
                d.act[0] = q + self._travel
        elif motor < 0.0:
            q = d.qpos[self._qadr_finger]
            if d.act[0] < q - self._travel:
                d.act[0] = q - self._travel
        self._act_prev = d.act[0]

    def _set_motor_compiled(self, motor: float) -> None:
        """:meth:`set_motor` compiled (:func:`myotact.bench.fast.motor`): the same set-points."""
        self._motor = _fast.motor(motor, self._ctrl, self._act, self._qpos, self._K, self._J)

    def step(self, n: int = 1) -> None:
        """Advance ``n`` ticks of 1 ms."""
        mujoco.mj_step(self.model, self.data, n)

    def sensor_volts(self) -> tuple[float, float]:
        """``(pressure_v, contact_v)`` as the ADC reads them: divider and strip, noise, 12 bit.

        Per call: one read of the thumb pad's touch sensor, one 2×34 product over the strip's
        touch sensors (total force and force moment along the strip), a pair of precomputed
        noise samples, and float arithmetic.
        """
        sd = self._sd
        k = self._k
        if k >= _NOISE_BLOCK:
            self._noise = (self._rng.standard_normal(2 * _NOISE_BLOCK)).tolist()
            k = 0
        self._k = k + 1
        # thumb pressure: the pad force through the fabric stack's lag, then the divider
        f = self._fabric_step(float(sd[self._i_pressure]), float(self.data.time))
        if self._pfail:
            p = 0.0
        else:
            r_s = self._ropen
            if f > self._f_open:
                r_s = self._r1n * f ** -self._alpha
            p = self._adc(self._sup * self._rref / (self._rref + r_s)
                          + self._pn * self._noise[2 * k])
        # contact-location strip: force-weighted mean strip coordinate (sums in site order)
        c = 0.0
        if not self._cfail and sd[self._i_fcontact] > 0.0:
            ftot = fmom = 0.0
            for f_i, s_i in zip(sd[self._strip].tolist(), self._strip_coords):
                ftot += f_i
                fmom += f_i * s_i
            if ftot >= self._fmin:
                c = self._adc(self._vlo + fmom / ftot * self._vspan
                              + self._cn * self._noise[2 * k + 1])
        return p, c

    def _sensor_volts_compiled(self) -> tuple[float, float]:
        """:meth:`sensor_volts` compiled (:func:`myotact.bench.fast.volts`): the same values."""
        return _fast.volts(self._next_noise(), self.data.time, self._sd, self._noise_a, self._K,
                           self._J)

    def _next_noise(self) -> int:
        """The compiled path's noise index of this tick (a new block drawn when one is used up),
        for a caller that runs :func:`myotact.bench.fast.volts` itself (``BenchDevice.tick``)."""
        k = self._k
        if k >= _NOISE_BLOCK:
            self._noise_a = self._rng.standard_normal(2 * _NOISE_BLOCK)
            k = 0
        self._k = k + 1
        return k

    def _noise_span(self, n: int) -> tuple[np.ndarray, int, int]:
        """For a caller that runs ``n`` ticks of :func:`myotact.bench.fast.volts` in one compiled
        call (:mod:`myotact.study.fastloop`): the noise block, this tick's index in it (a new
        block drawn when one is used up, as :meth:`_next_noise` would) and how many of the ``n``
        ticks it still covers. The caller stores the index after its last tick in ``_k``."""
        if self._k >= _NOISE_BLOCK:
            self._noise_a = self._rng.standard_normal(2 * _NOISE_BLOCK)
            self._k = 0
        return self._noise_a, self._k, min(int(n), _NOISE_BLOCK - self._k)

    def _adc(self, v: float) -> float:
        lo, hi = self._alo, self._ahi
        if v <= lo:
            return lo
        if v >= hi:
            return hi
        st = self._astep
        if st:
            return lo + round((v - lo) / st) * st
        return v

    def truth(self) -> Truth:
        """Motion capture, force plate and true sensor forces (recording and scoring ONLY)."""
        sd = self._sd
        ftot, fmom, fp = (self._truth_mat @ sd[self._strip]).tolist()
        fz, mx, my = self._plate()
        return Truth(
            t=float(self.data.time),
            object_pos=sd[self._i_opos:self._i_opos + 3].copy(),
            object_quat=sd[self._i_oquat:self._i_oquat + 4].copy(),
            aperture_m=self.aperture(),
            plate_force_n=fz,
            load_cells_n=self._cell_mat @ (fz, mx, my),
            pressure_force_n=float(sd[self._i_pressure]),
            strip_force_n=ftot,
            strip_s=fmom / ftot if ftot > 0 else math.nan,
            palmar_force_n=fp,
            dorsal_force_n=ftot - fp,
            finger_angle_rad=float(sd[self._i_fangle]),
            motor_torque_nm=float(sd[self._i_torque]),
        )

    def _plate(self):
        """Tared vertical force (+ down) and moments about the plate centre (N, N·m)."""
        sd = self._sd
        i, j = self._i_pforce, self._i_ptorque
        return (float(sd[i + 2]) - self._tare_fz, float(sd[j]) - self._tare_mx,
                float(sd[j + 1]) - self._tare_my)

    def plate_force(self) -> float:
        """Tared vertical force on the force plate, N (+ = load pushing down)."""
        return self._plate()[0]

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Motion capture of the object: position (m) and quaternion (w, x, y, z)."""
        sd = self.data.sensordata
        return sd[self._i_opos:self._i_opos + 3].copy(), sd[self._i_oquat:self._i_oquat + 4].copy()

    def object_in_hand(self) -> np.ndarray:
        """Motion capture of the object's centre in the hand's frame (m; x distal, z the hinge
        axis): constant while the grip holds; its change is the object's slide (or turn) in the
        grip. Truth, for scoring and benchmarks."""
        d = self.data
        h = self._hand_body
        return d.xmat[h].reshape(3, 3).T @ (d.xpos[self._object_body] - d.xpos[h])

    def aperture(self) -> float:
        """Grip aperture, m: distance of the fingertip and thumb-tip markers (on the pad axes;
        closed ≈ 0, open ≈ 0.105, holding the 2 cm cylinder ≈ 0.03–0.036)."""
        i, j = self._i_ftip, self._i_ttip
        x0, y0, z0, x1, y1, z1 = self._sd[[i, i + 1, i + 2, j, j + 1, j + 2]].tolist()
        return math.sqrt((x0 - x1) ** 2 + (y0 - y1) ** 2 + (z0 - z1) ** 2)

    def wrist_force(self) -> np.ndarray:
        """Force the hand exerts on the arm through the wrist (the weld), N, world frame."""
        d = self.data
        n = d.nefc
        # equality rows come first, in the order of the equalities: the coupling's one row,
        # then the weld's six (3 translational first)
        i = self._weld_row
        if i + 3 <= n and d.efc_type[i] == _EQ:
            ids = d.efc_id
            if ids[i] == self._weld_id and ids[i + 2] == self._weld_id:
                return d.efc_force[i:i + 3].copy()
        rows = np.flatnonzero((d.efc_type[:n] == _EQ) & (d.efc_id[:n] == self._weld_id))
        if len(rows) < 3:
            return np.zeros(3)
        self._weld_row = int(rows[0])
        return d.efc_force[rows[:3]].copy()

    def proprioception(self) -> BenchProprioception:
        """What the person senses: own wrist pose and load, the motor's sound, a stall."""
        sd = self._sd
        speed = float(sd[self._i_fspeed]) * self.finger_length_m
        vmax = self._vmax
        sound = min(1.0, abs(speed) / vmax)
        motor = abs(self._motor)
        stalled = motor > 0.05 and abs(speed) < 0.1 * motor * vmax
        i, j = self._i_wpos, self._i_wquat
        return BenchProprioception(self.data.time, sd[i:i + 3].copy(), sd[j:j + 4].copy(),
                                   self.wrist_force(), speed, sound, stalled,
                                   bool(sd[self._i_opos + 2] < self._floor_sound_z))

    def contacts(self) -> list[TrueContact]:
        """Every contact of the hand, with its strip location (Python scan: diagnostics only)."""
        m, d = self.model, self.data
        out = []
        f6 = np.zeros(6)
        fb = d.xpos[self._finger_body]
        fr = d.xmat[self._finger_body].reshape(3, 3)
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
            if b1 in self._hand_bodies:
                hg, og, hb = c.geom1, c.geom2, b1
            elif b2 in self._hand_bodies:
                hg, og, hb = c.geom2, c.geom1, b2
            else:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            side, x = ContactSide.NONE, math.nan
            if hb == self._finger_body:
                local = fr.T @ (c.pos - fb)
                x = float(np.clip(local @ self._strip_u / self.finger_length_m, 0.0, 1.0))
                # the side: of the contact point relative to the finger's axis polyline
                side = ContactSide.PALMAR if self._palmar_side(local) else ContactSide.DORSAL
            out.append(TrueContact(m.geom(hg).name, m.geom(og).name, c.pos.copy(),
                                   float(f6[0]), side, x))
        return out

    def _palmar_side(self, local: np.ndarray) -> bool:
        pts = self._finger_pts
        # nearest segment; palmar = right of the segment direction (towards −y of the finger)
        best, side = math.inf, True
        for a, b in zip(pts[:-1], pts[1:]):
            ab = b - a
            t = float(np.clip((local[:2] - a) @ ab / (ab @ ab), 0.0, 1.0))
            p = a + t * ab
            dist = float(np.linalg.norm(local[:2] - p))
            if dist < best:
                best = dist
                cross = ab[0] * (local[1] - a[1]) - ab[1] * (local[0] - a[0])
                side = cross < 0
        return side

    def state(self) -> np.ndarray:
        """The full physics state (MuJoCo ``mjSTATE_FULLPHYSICS``: time, positions, velocities,
        actuator activation, mocap target, ...): snapshot it during a trial to render a video
        later with :meth:`set_state` and :meth:`render`."""
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        out = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, out, spec)
        return out

    def set_state(self, state) -> None:
        """Restore a :meth:`state` snapshot (and recompute the derived quantities)."""
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.asarray(state, dtype=float)
        n = mujoco.mj_stateSize(self.model, spec)
        if state.shape != (n,):
            raise ValueError(f"state of shape {state.shape}: expected ({n},) from Bench.state()")
        mujoco.mj_setState(self.model, self.data, state, spec)
        mujoco.mj_forward(self.model, self.data)
        # the fabric starts settled at the restored force, the arm's force limit released
        # (neither is physics state)
        self._wd_lim = math.inf
        self._fabric.settle(float(self._sd[self._i_pressure]), float(self.data.time))
        self._load_kernel_state(motor=False)

    def model_xml(self) -> str:
        """The complete, self-contained MJCF of the simulated scene (for the recording)."""
        return self.spec.to_xml()

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised since the last reset, by name (empty when all is well)."""
        out = {}
        for i, name in enumerate(_WARNING_NAMES):
            n = int(self.data.warning[i].number)
            if n:
                out[name] = n
        return out

    def check(self) -> None:
        """Raise :class:`BenchError` on a MuJoCo warning or a non-finite state."""
        w = self.warnings()
        d = self.data
        if w:
            raise BenchError(f"MuJoCo warnings at t = {d.time:.3f} s: {w}")
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise BenchError(f"non-finite state at t = {d.time:.3f} s")

    def render(self, *, camera: str = "overview", width: int = 640, height: int = 480,
               show_sites: bool = False) -> np.ndarray:
        """An RGB frame (height, width, 3) uint8 of the scene, offscreen (EGL or OSMesa)."""
        key = (width, height)
        r = self._renderers.get(key)
        if r is None:
            r = mujoco.Renderer(self.model, height=height, width=width)
            self._renderers[key] = r
        opt = mujoco.MjvOption()
        if show_sites:
            opt.sitegroup[4] = 1
        r.update_scene(self.data, camera=camera, scene_option=opt)
        return r.render().copy()

    def close(self) -> None:
        """Release the renderers; motor at zero."""
        self.set_motor(0.0)
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()

    def __enter__(self) -> "Bench":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
