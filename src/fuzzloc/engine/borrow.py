"""Borrowed views: arrays that compiled callees use without counting references.

numba counts the references of every array a compiled function receives: an atomic
increment when it loads the argument and a decrement when it drops it (``NRT_incref`` /
``NRT_decref``). The propagation hands ``lo``, ``hi`` and an instance's slice of ``args`` to
a kernel for every contraction, and each kernel hands them on to its helpers, so a
contraction made a dozen atomic operations on the same few counters; with two threads
contracting levels of one bound array those counters' cache line bounced between the
cores. Measured on n = 14 (``perf``, one thread): 21 % of the propagation's time was in
those two functions.

A borrowed view is the same array (data, shape, strides) without its memory record, so
the counting finds nothing to count. It is valid while the array it was taken from is
alive: the propagation takes the views of arrays its own caller holds, and no kernel keeps
or returns one.
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["borrowed"]


@intrinsic
def borrowed(typingctx, arr):
    """A view of the array ``arr`` without its memory record (no reference counting)."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, signature, args):
        src = context.make_array(arr)(context, builder, value=args[0])
        view = context.make_array(arr)(context, builder)
        context.populate_array(view, data=src.data, shape=src.shape, strides=src.strides,
                               itemsize=src.itemsize, meminfo=None, parent=cgutils.get_null_value(view.parent.type))
        return view._getvalue()

    return arr(arr), codegen
