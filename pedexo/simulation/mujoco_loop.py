"""The tick loop of the MuJoCo walk (:func:`pedexo.simulation.mujoco_engine.simulate_mujoco`):
the controller at the control rate with zero-order hold, MuJoCo's physics steps in between,
and after every physics step the walk's events and checks (touchdown, the landing's impulse,
the trailing foot's double support, fall, flight, slip).

The per-step part reads MuJoCo's buffers directly (views kept for the whole run, scalars by
``item``) and keeps the legs as indices: it runs 10⁴ times per simulated second, and small
NumPy operations and dictionaries there cost more than the physics step itself.
"""

from __future__ import annotations

import math
import time
from typing import Any

import mujoco
import numpy as np

from ..conventions import LEGS, relabel_torques
from ..dynamics import ankle_in_foot
from ..fitting import actuator_friction
from .controllers import Controller
from .options import SimOptions
from .result import RunRecord

__all__ = [
    "FLIGHT_TIME",
    "LANDING_WINDOW",
    "LOADED",
    "SLIP_SPEED",
    "SLIP_TIME",
    "TIMESTEP",
    "close_landing",
    "debounce_liftoff",
    "run_ticks",
]

TIMESTEP = 1e-4
"""MuJoCo's physics step [s]."""
SLIP_SPEED, SLIP_TIME, FLIGHT_TIME = 0.05, 0.01, 0.005
"""A slip: sliding faster than 5 cm/s for 10 ms; a lift-off: no foot down for 5 ms."""
LOADED = 0.01
"""The trailing foot's normal force [body weights] above which ``on_contact`` reports double
support (:data:`pedexo.simulation.double_support.LIFTOFF_FORCE`'s fraction)."""
LANDING_WINDOW = 0.02
"""How long after a touchdown the landing's impulse is integrated [s]."""


def run_ticks(
    w: Any,
    controller: Controller,
    o: SimOptions,
    stance: str,
    substeps: int,
    period: float,
    leg_length: float,
    peak: float,
) -> RunRecord:
    """Walk the :class:`~pedexo.simulation.mujoco_engine.MujocoWalker` ``w`` for
    ``o.duration`` [s] from its current state with ``stance`` on the ground: ``substeps``
    physics steps per control ``period`` [s]; ``leg_length`` [m] scales the fall height and
    ``peak`` [N·m] is the saturation limit. Returns the run's record, with ``ankle_moment``
    (n,) [N·m]: per row, the moment the child's stance ankle carries (plantarflexor +,
    :mod:`pedexo.dynamics.ankle`) under MuJoCo's contact wrench on the stance foot, averaged
    as the stance force is."""
    m, d = w.m, w.d
    rec = RunRecord()
    wall = time.perf_counter()
    qpos, xpos, xmat, ext, qfrc = d.qpos, d.xpos, d.xmat, d.cfrc_ext, d.qfrc_applied
    step_physics, forces_after = mujoco.mj_step, mujoco.mj_rnePostConstraint
    body = [w.foot_body[leg] for leg in LEGS]
    geom = [w.foot_geom[leg] for leg in LEGS]
    motors = [w.order[leg][1][3:] for leg in LEGS]  # stance hip, knee, swing hip, knee dofs
    z_index, pitch_index = (int(i) for i in w.order[stance][0][1:3])  # the root's, either leg
    # the stance contact's height under the foot frame: MujocoWalker.hip_height's, inlined for
    # the check after every physics step (R cos d: the arc's bottom, d = 0, or an edge)
    radius, (heel, toe) = w.rocker_radius, w.model.sole_pitch_range
    atan2, cos = math.atan2, math.cos
    ankle_x, ankle_z = ankle_in_foot(w.model)  # a fixed point of either foot's body
    com, root = d.subtree_com, int(m.body_rootid[body[0]])
    rec.ankle_moment = []
    s = LEGS.index(stance)
    n_ticks = math.floor(o.duration / period + 1e-9)
    h_min = o.fall_height * leg_length
    mu, fall_pitch, friction = o.ground_friction, o.fall_pitch, o.friction
    edge = 0.98 * mu
    slip_since = flight_since = None
    swing_was_down = True
    landing: dict[str, Any] | None = None
    # the trailing foot (always the swing leg) after each touchdown and at the start: since
    # when it is down, and since when it has been off (a stiff sole's contact flickers)
    trailing_since: float | None = 0.0
    trailing_off: float | None = None
    trailing_times: list[float | None] = []
    step = 0
    u = np.zeros(4)
    # A row's stance force is the mean over the physics steps that follow it until the next
    # row (a force plate's 1 kHz sample): the instantaneous force of a stiff sole chatters.
    row, fx_sum, fz_sum, ma_sum, n_sum = -1, 0.0, 0.0, 0.0, 0

    def ankle_moment(b: int) -> float:
        """The internal ankle moment of foot body b under its contact wrench (cfrc_ext: about
        the tree's centre of mass c, world axes): −[τ + (c − A) × F]_y about the ankle A."""
        fx, fz = ext.item(b, 3), ext.item(b, 5)
        ax = xpos.item(b, 0) + xmat.item(b, 0) * ankle_x + xmat.item(b, 2) * ankle_z
        az = xpos.item(b, 2) + xmat.item(b, 6) * ankle_x + xmat.item(b, 8) * ankle_z
        cx, cz = com.item(root, 0), com.item(root, 2)
        return -(ext.item(b, 1) + (cz - az) * fx - (cx - ax) * fz)

    def close_row() -> None:
        if row >= 0 and n_sum:
            rec.force[row] = np.array([fx_sum, fz_sum]) / n_sum
            rec.ankle_moment[row] = ma_sum / n_sum

    def sample(t: float, u_row: np.ndarray) -> None:
        nonlocal row, fx_sum, fz_sum, ma_sum, n_sum
        close_row()
        q, dq = w.pinned_state(LEGS[s])
        rec.t.append(t)
        rec.x.append(np.concatenate([q, dq]))
        rec.u.append(u_row.copy())
        rec.force.append(w.foot_forces()[LEGS[s]])  # cfrc_ext up to date when in contact
        rec.ankle_moment.append(ankle_moment(body[s]) if d.ncon else 0.0)
        rec.step.append(step)
        row, fx_sum, fz_sum, ma_sum, n_sum = len(rec.t) - 1, 0.0, 0.0, 0.0, 0

    def fail(t: float, outcome: str, detail: str) -> None:
        rec.outcome, rec.failure_time, rec.detail = outcome, float(t), detail

    qfrc[:] = 0.0  # the motors' four dofs are the same either way; the rest stays zero
    # a controller with on_contact is told at each tick whether both feet are down, as a load
    # cell reports it: the trailing foot's mean normal force over the last tick (a stiff sole's
    # contact flickers within a tick) above LOADED body weights; before any physics step, down
    # (the walk starts at a touchdown, as trailing_since = 0 says)
    on_contact = getattr(controller, "on_contact", None)
    report = on_contact if callable(on_contact) else None
    loaded = LOADED * float(np.sum(m.body_mass)) * abs(float(m.opt.gravity[2]))
    trailing_fz, trailing_n = 0.0, 0
    for _ in range(n_ticks):
        q, dq = w.pinned_state(LEGS[s])
        if report is not None:
            report(trailing_fz / trailing_n > loaded if trailing_n else True)
            trailing_fz, trailing_n = 0.0, 0
        u = np.asarray(controller(q, dq), dtype=float)
        if o.saturate:
            u = np.clip(u, -peak, peak)
        sample(float(d.time), u)
        qfrc[motors[s]] = u
        for _ in range(substeps):
            if friction:
                qfrc[motors[s]] = u - actuator_friction(d.qvel[motors[s]])
            step_physics(m, d)
            t = d.time
            if d.ncon:
                forces_after(m, d)
                fx, fz = ext.item(body[s], 3), ext.item(body[s], 5)
                ma_sum += ankle_moment(body[s])
                con = d.contact
                down = con.geom[con.dist < 0].ravel().tolist()
                stance_down, swing_down = geom[s] in down, geom[1 - s] in down
            else:
                fx = fz = 0.0
                stance_down = swing_down = False
            fx_sum += fx
            fz_sum += fz
            n_sum += 1
            if report is not None:
                trailing_fz += ext.item(body[1 - s], 5) if d.ncon else 0.0
                trailing_n += 1
            if landing is not None:
                landing["impulse"] += (fx * TIMESTEP, fz * TIMESTEP)
                if not swing_down:
                    landing["trailing_off"] = True
                if t - landing["time"] >= LANDING_WINDOW:
                    close_landing(rec, landing, mu)
                    landing = None
            if trailing_since is not None:
                if swing_down:
                    trailing_off = None
                elif trailing_off is None:
                    trailing_off = t
                elif t - trailing_off >= FLIGHT_TIME:  # off for good, not a soft bounce
                    trailing_times.append(trailing_off - trailing_since)
                    trailing_since = None
            if swing_down and not swing_was_down:
                p_sw, p_st = w.foot_position(LEGS[1 - s]), w.foot_position(LEGS[s])
                if p_sw[0] > p_st[0]:  # touchdown in front: an impact, the legs swap roles
                    if landing is not None:
                        close_landing(rec, landing, mu)
                    x_minus = np.concatenate(w.pinned_state(LEGS[s]))
                    close_row()
                    so_far, so_far_ankle = rec.force[row], rec.ankle_moment[row]
                    sample(t, u)  # the pre-impact row: the force of the tick so far
                    rec.force[-1], rec.ankle_moment[-1] = so_far, so_far_ankle
                    s = 1 - s
                    stance_down, swing_down = swing_down, stance_down
                    trailing_fz, trailing_n = 0.0, 0  # the trailing foot is the other now
                    fx, fz = ext.item(body[s], 3), ext.item(body[s], 5)
                    step += 1
                    u = relabel_torques(u)  # the motors keep their torques until the tick
                    qfrc[motors[s]] = u
                    x_plus = np.concatenate(w.pinned_state(LEGS[s]))
                    landing = {"time": t, "impulse": np.zeros(2), "trailing_off": False}
                    if trailing_since is not None:  # the previous trailing foot never left
                        trailing_times.append(None)
                    trailing_since, trailing_off = t, None
                    rec.impacts.append(
                        {
                            "time": t,
                            "step_length": w.step_length(LEGS[1 - s], LEGS[s]),
                            "x_minus": x_minus,
                            "x_plus": x_plus,
                            "trailing_foot_velocity": np.full(2, np.nan),
                        }
                    )
                    sample(t, u)
                    slip_since = None
            swing_was_down = swing_down
            pitch = qpos.item(pitch_index)
            foot_z = xpos.item(body[s], 2)
            if radius:
                phi = atan2(xmat.item(body[s], 2), xmat.item(body[s], 0))
                foot_z -= radius * cos(phi - min(max(phi, heel), toe))
            hip = qpos.item(z_index) - foot_z
            if abs(pitch) > fall_pitch or hip < h_min:
                fail(t, "fall", f"torso pitch {pitch:.3f} rad, hip height {hip:.3f} m")
                break
            if not (stance_down or swing_down):
                flight_since = t if flight_since is None else flight_since
                if t - flight_since > FLIGHT_TIME:
                    fail(t, "stance_liftoff", f"no foot on the ground since {flight_since:.4f} s")
                    break
            else:
                flight_since = None
            # the state has not moved since the contacts were read
            on_edge = fz > 0 and abs(fx) >= edge * fz
            v = w.foot_speed(LEGS[s]) if stance_down and on_edge else 0.0
            if abs(v) > SLIP_SPEED:
                slip_since = t if slip_since is None else slip_since
                if t - slip_since > SLIP_TIME:
                    detail = f"{LEGS[s]} foot sliding at {v:.3f} m/s since {slip_since:.4f} s"
                    fail(t, "stance_slip", detail)
                    break
            else:
                slip_since = None
        if rec.outcome != "completed":
            break
        if o.max_steps is not None and len(rec.impacts) >= o.max_steps:
            break
    if landing is not None:
        close_landing(rec, landing, mu)
    debounce_liftoff(rec.impacts, trailing_times)
    if rec.t[-1] < float(d.time):
        sample(float(d.time), u)
    close_row()
    rec.free_acceleration = np.full((len(rec.t), 2), np.nan)
    rec.u = np.array(rec.u, dtype=float).reshape(-1, 4)
    rec.force = np.array(rec.force, dtype=float).reshape(-1, 2)
    rec.ankle_moment = np.array(rec.ankle_moment, dtype=float)
    rec.stats = {
        "physics_steps": round(d.time / TIMESTEP),
        "trailing_contact_times": trailing_times,
        "wall_time": time.perf_counter() - wall,
    }
    return rec


def debounce_liftoff(impacts: list[dict[str, Any]], trailing_times: list[float | None]) -> None:
    """Each landing's ``liftoff_ok`` from the debounced record of the trailing foot: it holds
    when the foot left the ground for good (off for at least :data:`FLIGHT_TIME`) within
    :data:`LANDING_WINDOW` of the touchdown, not when a stiff sole's contact flickered off for
    a physics step or two. ``trailing_times[k + 1]`` belongs to impact k (``[0]`` to the
    start; None: the foot stayed down until the next touchdown). A landing whose run ended
    before its foot's lift-off was decided keeps what the window saw."""
    for impact, down in zip(impacts, trailing_times[1:]):
        impact["liftoff_ok"] = down is not None and down <= LANDING_WINDOW
        impact["valid"] = impact["normal_ok"] and impact["friction_ok"] and impact["liftoff_ok"]


def close_landing(rec: RunRecord, landing: dict[str, Any], mu: float) -> None:
    """The landing's impulse and flags, on its impact record (the last one); the lift-off
    flag is the window's raw contact test, until :func:`debounce_liftoff` decides it."""
    impact = rec.impacts[-1]
    impulse = landing["impulse"]
    impact["impulse"] = impulse
    impact["normal_ok"] = bool(impulse[1] > 0)
    impact["friction_ok"] = bool(abs(impulse[0]) <= mu * impulse[1])
    impact["liftoff_ok"] = bool(landing["trailing_off"])
    impact["valid"] = impact["normal_ok"] and impact["friction_ok"] and impact["liftoff_ok"]
