"""The events of the hybrid simulation, its outcomes, and the tolerated contact episodes.

Every event is a function of the state that must stay ≥ 0 (:meth:`ClosedLoop.observe
<pedexo.simulation.closed_loop.ClosedLoop.observe>` returns them in :class:`Event` order); the
integrator stops where one crosses zero downwards. The impact ends a step; the others end the
walk, except the stance-contact events, whose violations shorter than the ``contact_grace`` are
recorded as :class:`ContactEpisode` s and tolerated (:class:`ContactEpisodes`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import IntEnum
from typing import Any

__all__ = ["CONTACT_OUTCOMES", "OUTCOMES", "ContactEpisode", "ContactEpisodes", "Event"]


class Event(IntEnum):
    """The event functions, in the order of :meth:`ClosedLoop.observe`."""

    IMPACT = 0
    """E_v = 0 downwards with E_h > 0: the swing foot lands in front (14)."""
    SCUFF = 1
    """E_v < −scuff_tolerance while E_h ≤ 0: the swing foot digs into the ground."""
    PITCH = 2
    """|torso pitch| beyond ``fall_pitch``."""
    HEIGHT = 3
    """Hip height below ``fall_height`` × leg length."""
    PHASE = 4
    """dθ/dt reaches ``min_phase_rate``: the hip stops moving forward."""
    NORMAL = 5
    """The stance foot's normal force reaches 0 (the ground would have to pull)."""
    FRICTION = 6
    """The stance foot's force leaves the friction cone (|F_x| > μ F_z)."""
    LIFTOFF = 7
    """The stance foot, with its contact removed, would accelerate away from the ground."""


OUTCOMES = {
    "completed": "ran for the whole duration (or the requested number of steps)",
    "fall": "torso pitch or hip height out of bounds",
    "scuffing": "swing foot below the ground (beyond the tolerance) before it is in front",
    "invalid_impact": "impact with F^N <= 0, |F^T| > mu F^N or a trailing foot not lifting",
    "ground_pulls": "stance-foot normal force <= 0 (the ground would have to pull) for longer "
    "than contact_grace",
    "stance_slip": "stance-foot force outside the friction cone for longer than contact_grace",
    "stance_liftoff": "the stance foot would accelerate away from the ground on its own (its "
    "free normal acceleration points up) for longer than contact_grace",
    "phase_not_increasing": "phase rate d(theta)/dt <= 0",
    "push_contact": "the ground cannot supply the push's reaction impulse at the stance foot",
    "off_sole": "a rocker foot's contact point past its sole's toe or heel: results of pedexo "
    "before its feet pivoted about their edges (pedexo.simulation.sole); no walk ends so now",
    "controller_error": "the controller raised an error (e.g. singular decoupling matrix)",
    "integration_error": "non-finite state or step size underflow",
}
"""Every ``Simulation.outcome`` with its meaning."""

CONTACT_OUTCOMES = {
    Event.NORMAL: "ground_pulls",
    Event.FRICTION: "stance_slip",
    Event.LIFTOFF: "stance_liftoff",
}
"""The stance-contact events and the outcome each one names."""


@dataclass
class ContactEpisode:
    """A stance-contact violation: kind (an outcome name), start and end [s], step index."""

    kind: str
    start: float
    step: int
    end: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON record of a simulation file."""
        return asdict(self)


class ContactEpisodes:
    """The open and closed contact episodes of one run, with their grace period.

    While an episode is open, its event function is watched with the opposite sign
    (:attr:`sign`), so that the recovery is the next event; at its deadline (start + grace)
    a lasting violation is a failure.
    """

    def __init__(self, grace: float):
        self.grace = float(grace)
        self.open: dict[Event, ContactEpisode] = {}
        self.closed: list[ContactEpisode] = []
        self.sign = [1.0] * len(Event)

    @property
    def tolerated(self) -> bool:
        """True when violations shorter than the grace are tolerated (grace > 0)."""
        return self.grace > 0

    def toggle(self, event: Event, t: float, step: int) -> None:
        """The event function of ``event`` changed sign: open or close its episode."""
        if self.sign[event] > 0:
            self.open[event] = ContactEpisode(CONTACT_OUTCOMES[event], float(t), step)
            self.sign[event] = -1.0
        else:
            self.close(event, t)

    def close(self, event: Event, t: float) -> None:
        episode = self.open.pop(event)
        episode.end = float(t)
        self.closed.append(episode)
        self.sign[event] = 1.0

    def close_all(self, t: float) -> None:
        for event in list(self.open):
            self.close(event, t)

    def next_deadline(self, t_end: float) -> float:
        """The earliest deadline of an open episode, or ``t_end``."""
        return min([t_end, *(e.start + self.grace for e in self.open.values())])

    def lasting(self, t: float) -> Event | None:
        """An open episode that has reached its deadline at t, if any."""
        for event, episode in self.open.items():
            if t >= episode.start + self.grace - 1e-12:
                return event
        return None
