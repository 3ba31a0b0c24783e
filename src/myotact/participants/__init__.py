"""Simulated participants: sEMG from intent, perception, the no-vision policy, the population.

    from myotact.participants import Participant, Population, draw_cohort

Sees the world only through what a person could sense (see docs/participants.md).
"""
from myotact.participants.emg import EmgParams, EmgSynth
from myotact.participants.perception import (CuePerception, PerceptionParams, TactorPercept,
                                             TactorPerception, learning_factor)
from myotact.participants.policy import (Action, Phase, Policy, PolicyParams, Proprioception,
                                         TaskKnowledge)
from myotact.participants.population import (Participant, ParticipantParams, Population,
                                             draw_cohort)

__all__ = ["EmgParams", "EmgSynth", "CuePerception", "PerceptionParams", "TactorPercept",
           "TactorPerception", "learning_factor", "Action", "Phase", "Policy", "PolicyParams",
           "Proprioception", "TaskKnowledge", "Participant", "ParticipantParams", "Population",
           "draw_cohort"]
