"""Files in and out: motion scenario files (``fuzzloc-motion/1``)."""

from .motion import (
    KINDS,
    MOTION_FORMAT,
    Motion,
    MotionError,
    MotionTruth,
    build_motion,
    load_motion,
    motion_to_dict,
    parse_motion,
    save_motion,
    sequence,
)

__all__ = [
    "MOTION_FORMAT",
    "KINDS",
    "MotionError",
    "MotionTruth",
    "Motion",
    "sequence",
    "build_motion",
    "load_motion",
    "parse_motion",
    "motion_to_dict",
    "save_motion",
]
