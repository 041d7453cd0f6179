"""The names that boxes, files and results share: matrix kinds, pose variables, level statuses.

Defined once, at the bottom of the layers, so that every module (the compiled engine too)
spells them the same way.
"""

from __future__ import annotations

__all__ = ["MATRIX_KEYS", "MEASUREMENT_KEYS", "ANGLE_KEYS", "POSE_KEYS", "STATUS_OK", "STATUS_EMPTY", "MAX_ROBOTS", "TRACK_LEVELS",
           "CONSTRAINT_NAMES"]

#: the matrices a scenario may hold: the three measurements and the generic matrix of ``sym``
MATRIX_KEYS = ("azimuth", "distance", "bearing", "matrix")
#: the measured matrices (those of robot-to-robot measurements)
MEASUREMENT_KEYS = ("azimuth", "distance", "bearing")
#: the matrices of angles (arcs modulo 2π)
ANGLE_KEYS = ("azimuth", "bearing")
#: the pose variables of a box, each ``(L, n)``: positions and the heading θ
POSE_KEYS = ("x", "y", "heading")
#: the status of a level whose contracted cuts are all non-empty
STATUS_OK = "ok"
#: the status of a level found inconsistent: every cut there is empty
STATUS_EMPTY = "empty"
#: the constraint names of contract and localize (the keys of :data:`fuzzloc.solve.CONSTRAINTS`)
CONSTRAINT_NAMES = ("sym", "az", "dist", "azdist", "br", "brdist", "azloop", "brcos")
#: the most robots a file may declare: robot indices are 32-bit integers in the engine's tables, and
#: a pair's key ``i n + j`` must fit in 64 bits (a run is refused long before, by its resources)
MAX_ROBOTS = 2**31 - 1
#: the levels a moving group is tracked at by default (``fuzzloc.track``, ``fuzzloc track``): the support,
#: whose cuts carry the guarantee of the error model's bounds, and the middle
TRACK_LEVELS = (0.0, 0.5)
