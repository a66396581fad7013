"""Hazards around the formation: static obstacles and traffic ships, their geometry (clearances, CPA and TCPA,
COLREGs encounter classes, ship domains), their observation and their safety metrics, all inside the compiled
outputs of every env view. The env option is ``hazards=`` (a preset name of :data:`HAZARD_PRESETS`, a
:class:`HazardSpec` or a dict of its fields) with ``observe_hazards=k``; docs/hazards.md tells the whole story."""

from .geometry import ENCOUNTER_CLASSES, cpa_tcpa, encounter_class, hull_obstacle_clearance, in_domain
from .spec import (ENCOUNTER_KINDS, HAZARD_PRESETS, HAZARD_SENSORS, Encounter, HazardSensor, HazardSpec, Obstacle,
                   TrafficShip, hazard_spec)
from .world import HAZARD_METRICS, HAZARD_OBS, HazardWorld

__all__ = ["ENCOUNTER_CLASSES", "ENCOUNTER_KINDS", "HAZARD_METRICS", "HAZARD_OBS", "HAZARD_PRESETS", "HAZARD_SENSORS",
           "Encounter", "HazardSensor", "HazardSpec", "HazardWorld", "Obstacle", "TrafficShip", "cpa_tcpa",
           "encounter_class", "hazard_spec", "hull_obstacle_clearance", "in_domain"]
