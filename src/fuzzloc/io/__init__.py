"""Files in and out: motion scenario files (``fuzzloc-motion/1``) and the MRCLAM importer (``io.mrclam``)."""

from . import motion, motion_read
from .motion import *  # noqa: F401,F403  (the public names of motion files, listed once in motion.__all__)
from .motion_read import *  # noqa: F401,F403

__all__ = list(motion.__all__) + list(motion_read.__all__)
