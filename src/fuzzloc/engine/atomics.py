"""An atomic counter for compiled code: the threads of a propagation take their levels from one
ticket inside their own compiled (``njit``, ``nogil``) call, so no Python loop hands out levels.

The intrinsic is compiled into its ``njit`` callers (this module is among those ``jit_cache``
hashes: an edit here compiles them again).
"""

from __future__ import annotations

from numba import types
from numba.extending import intrinsic

__all__ = ["take_ticket"]


@intrinsic
def take_ticket(typingctx, counter):
    """The value of ``counter[0]`` (an int64 vector), incremented by one in the same atomic step
    (sequentially consistent): each thread sharing the counter gets each value once."""
    if not (isinstance(counter, types.Array) and counter.ndim == 1 and counter.dtype == types.int64):
        return None

    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, value=args[0])
        one = context.get_constant(types.int64, 1)
        return builder.atomic_rmw("add", array.data, one, "seq_cst")

    return types.int64(counter), codegen
