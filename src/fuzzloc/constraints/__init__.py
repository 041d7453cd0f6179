"""The paper's matrix contractors, vectorized over levels and robot pairs / triples."""

from .azimuth import Azimuth
from .bearing import Bearing
from .distance import Distance
from .mixed import LawOfSines
from .stronger import AzimuthLoop, BearingCosines
from .symmetric import Symmetric

__all__ = ["Symmetric", "Azimuth", "Distance", "LawOfSines", "Bearing", "AzimuthLoop", "BearingCosines"]
