"""Files in and out: motion scenario files (``fuzzloc-motion/1``) and the MRCLAM importer (``io.mrclam``)."""

from . import motion
from .motion import *  # noqa: F401,F403  (the public names of motion files, listed once in motion.__all__)

__all__ = list(motion.__all__)
