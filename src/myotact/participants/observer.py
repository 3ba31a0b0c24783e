"""The observer's beliefs (myotact.participants.policy): is the object in the hand, where is it,
and what a trial taught about the aim. Pure functions of the percepts a person has; no
randomness, no condition."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["HandBelief", "ObjectBelief", "Lesson"]


@dataclass(frozen=True)
class Lesson:
    """What a trial taught about the aim: the believed object position of the first reach was
    off by ``offset_m`` (horizontal, m), known with SD ``sd_m`` (the lesson's noise)."""

    offset_m: np.ndarray
    sd_m: float


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


def _logistic(x: float) -> float:
    # 1 / (1 + e^−x), and 0 where e^−x overflows (a belief certain of the contrary)
    return 0.0 if x < -700.0 else 1.0 / (1.0 + math.exp(-x))


class HandBelief:
    """Is the object in the hand? A log-odds belief from the closure's cues.

    The heard finger travel: a Gaussian likelihood around the travel of a closure that holds
    (``travel_hold_m``) and of one on nothing (``travel_empty_m``), SD ``travel_noise`` × mean.
    The tactor: palmar, dorsal or no vibration, with the likelihoods a person learns
    (``p_vibration_*``, ``p_dorsal_*``), weighted by ``trust`` — learned from the closures taken
    as held so far: felt ÷ (felt + silent + n0). A tactor that never vibrated has trust 0 and
    changes nothing.
    """

    def __init__(self, params, trust: float):
        self.p = params
        self.trust = float(trust)
        self.log_odds = _logit(params.hold_prior)
        self.load_llr = 0.0       # the load felt now while carrying (replaced each period)

    @property
    def p_hold(self) -> float:
        return _logistic(self.log_odds + self.load_llr)

    def carry_load(self, lighter_n: float, weight_n: float, sd_n: float) -> float:
        """While carrying: the hand feels ``lighter_n`` (N) lighter than the load one is used
        to. Held, the change is ≈ 0; dropped, it is the object's weight ``weight_n``; Gaussian
        with SD ``sd_n``. The log-likelihood ratio of the present change replaces the last one
        (the percept is a level, not news to add up). Returns p(held)."""
        self.load_llr = -(lighter_n * weight_n - 0.5 * weight_n * weight_n) / (sd_n * sd_n)
        return self.p_hold

    def forget_load(self) -> None:
        """Not carrying: the load says nothing of the hold."""
        self.load_llr = 0.0

    def closure(self, travel_hat_m: float, tactor: int) -> float:
        """The belief after a closure: heard travel (m) and the tactor then (0 nothing felt, 1
        palmar or undecided, 2 dorsal). Returns p(held)."""
        p = self.p
        mh, me = p.travel_hold_m, p.travel_empty_m
        sh, se = max(p.travel_noise * mh, 1e-4), max(p.travel_noise * me, 1e-4)
        llr_travel = (-0.5 * ((travel_hat_m - mh) / sh) ** 2 - math.log(sh)
                      + 0.5 * ((travel_hat_m - me) / se) ** 2 + math.log(se))
        self.log_odds = _logit(p.hold_prior) + llr_travel + self.trust * self._llr_tactor(tactor)
        self.load_llr = 0.0
        return self.p_hold

    def _llr_tactor(self, tactor: int) -> float:
        p = self.p
        if tactor == 0:
            return math.log((1.0 - p.p_vibration_held) / (1.0 - p.p_vibration_empty))
        if tactor == 2:
            return math.log(p.p_vibration_held * p.p_dorsal_held
                            / (p.p_vibration_empty * p.p_dorsal_empty))
        return math.log(p.p_vibration_held * (1.0 - p.p_dorsal_held)
                        / (p.p_vibration_empty * (1.0 - p.p_dorsal_empty)))

    def vibration_lost(self) -> float:
        """The vibration of a held object stopped (or never came while carrying)."""
        self.log_odds += self.trust * self._llr_tactor(0)
        return self.p_hold

    def holds(self) -> bool:
        return self.p_hold > self.p.criterion

    def silent_tap_likelihood(self) -> float:
        """How much likelier a finger tap's silence is with the object between fingers and thumb
        than without (the closure's likelihoods of a silent tactor, weighted by trust; 1 with
        trust 0)."""
        return math.exp(self.trust * self._llr_tactor(0))

    def between_after_silent_tap(self) -> float:
        """p(the object lies between fingers and thumb) after a finger tap whose whole reach
        brought no vibration: the prior, and a silent tactor weighted by its trust (the same
        likelihoods as at a closure: something between the fingers would have vibrated). With
        trust 0 the silence says nothing and the prior stands."""
        return _logistic(_logit(self.p.hold_prior) + self.trust * self._llr_tactor(0))


class ObjectBelief:
    """Where is the object? Named hypotheses (position, probability); a search of the most
    probable one that finds nothing multiplies it by ``miss_likelihood``."""

    def __init__(self, miss_likelihood: float):
        self.miss = float(miss_likelihood)
        self.sites: dict[str, list] = {}

    def only(self, name: str, pos) -> None:
        self.sites = {name: [np.asarray(pos, float).copy(), 1.0]}

    def set(self, weights: dict[str, tuple]) -> None:
        """``{name: (pos, weight)}`` → normalised hypotheses."""
        tot = sum(w for _, w in weights.values()) or 1.0
        self.sites = {n: [np.asarray(p, float).copy(), w / tot] for n, (p, w) in weights.items()}

    def moved(self, name: str, delta) -> None:
        """Touches put hypothesis ``name`` ``delta`` (m) from where it was believed."""
        if name in self.sites:
            self.sites[name][0] = self.sites[name][0] + np.asarray(delta, float)

    @property
    def best(self) -> str:
        return max(self.sites, key=lambda n: self.sites[n][1])

    def missed(self, name: str) -> str:
        """A search at ``name`` found nothing; returns the now most probable site."""
        if name in self.sites and len(self.sites) > 1:
            self.sites[name][1] *= self.miss
            tot = sum(v[1] for v in self.sites.values())
            for v in self.sites.values():
                v[1] /= tot
        return self.best
