r"""The robot model of eq. 1 over one step, as a contractor both ways.

Eq. 1 of the paper: :math:`\dot x = v\cos\theta`, :math:`\dot y = v\sin\theta`,
:math:`\dot\theta = u_1` (the turn rate :math:`\omega`), :math:`\dot v = u_2`. Odometry gives,
over a step of duration :math:`h` from pose :math:`a` to pose :math:`b`, cuts :math:`V` and
:math:`\Omega` that hold the true speed and turn rate *at every instant* of the step (the true
inputs may vary inside them). Then, for every such trajectory:

1. :math:`\theta_b - \theta_a = \int_0^h \omega(s)\,ds \in h\,\Omega` (the mean of a function
   with values in an interval lies in it).
2. The headings on the way, :math:`\theta(s) = \theta_a + \int_0^s\omega = \theta_b - \int_s^h
   \omega`, lie in :math:`\Phi = (\theta_a + [0, h]\,\Omega) \cap (\theta_b - [0, h]\,\Omega)`.
3. :math:`x_b - x_a = \int_0^h v(s)\cos\theta(s)\,ds \in h\,\mathrm{hull}\{v\cos\varphi\} \subseteq
   h\,V\cos\Phi`, and :math:`y_b - y_a \in h\,V\sin\Phi` (the mean-value form).

Each relation is used forward (prediction: :math:`b` from :math:`a`) and backward (smoothing:
:math:`a` from :math:`b`). The inputs and the duration are only read: an input cut is a bound
at every instant, not one unknown value, so narrowing it from one step would be wrong for the
next. The duration's bounds enclose the exact difference of the two times (TwoSum). Headings
are real numbers on one continuous branch; where nothing bounds a turn rate, the next heading
may take any branch and starts in :math:`[-\pi, \pi]` (every relation after it sees headings
modulo :math:`2\pi` or through differences). The compiled contractor is
:func:`fuzzloc.engine.motion_kernels.motion_step`; :func:`predict` is the same forward enclosure in
numpy, over arrays of steps.
"""

from __future__ import annotations

from . import intervals as I
from .intervals import IntervalArray

__all__ = ["predict"]


def predict(x: IntervalArray, y: IntervalArray, heading: IntervalArray, v: IntervalArray, omega: IntervalArray,
            h: IntervalArray) -> tuple[IntervalArray, IntervalArray, IntervalArray]:
    """The poses reachable after ``h``: enclosures of ``{(x_b, y_b, θ_b)}`` over every trajectory
    of eq. 1 from a pose in ``(x, y, heading)`` with inputs in ``v`` and ``omega`` at every instant.

    All arguments broadcast together (one step per element); returns ``(x_b, y_b, heading_b)``.
    """
    turn = h * omega
    heading_b = heading + turn
    zero_to_h = I.hull(I.interval(0.0), h)
    sweep = heading + zero_to_h * omega
    speed = h * v
    return x + speed * I.cos(sweep), y + speed * I.sin(sweep), heading_b
