"""Instance data of multiservice-UAV missions: the schema, loading, saving and generation."""

from .errors import InputError, InstanceError
from .instance import EQUIPMENT, MISSION_EQUIPMENT, MISSIONS, Instance
from .io import bundled_names, content_hash, dumps_instance, load, parse, save, to_dict

__all__ = [
    "EQUIPMENT",
    "MISSIONS",
    "MISSION_EQUIPMENT",
    "InputError",
    "Instance",
    "InstanceError",
    "bundled_names",
    "content_hash",
    "dumps_instance",
    "load",
    "parse",
    "save",
    "to_dict",
]
