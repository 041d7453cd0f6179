"""The kernels called through their address, so that the propagation loops do not compile them again.

numba links the machine code of every compiled function a caller calls into the caller's own
module, whole, and optimises and emits it again there (``docs/engine.md``, "Compile cost"). The
tree of kernels (a few thousand lines of interval arithmetic) was therefore compiled once in
its own functions and once more in each propagation loop that called it: the still engine's
``propagate._run_levels``, tracking's ``_propagate`` and ``_relaxed_levels``. Here the kernels
are reached through two compiled entries of plain C arguments (a kind, three pointers and two
lengths), :func:`still_kernels` and :func:`moving_kernels`, each compiled once with the kernels
it dispatches; the loops call them by address (:func:`call`, numba's C wrapper of the entry),
which links nothing. The loops then compile without the kernels, and in parallel with them
(``engine/parallel_warm.py``: they no longer wait for the kernels' chain).

An address is a value of this process: the loops receive it as an argument (:func:`addresses`),
so their cached machine code holds none. Nothing changes in what is computed: the same kernels
on the same bounds, in the same order (``tests/test_kernel_calls.py``).
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import carray, types
from numba.core import cgutils
from numba.extending import intrinsic

from ..jit_internal import njit_internal
from .kernels import MOTION, MOTION_MOD, SHAVE, contract_still
from .motion_kernels import motion_step, motion_step_mod
from .shaving import shave

__all__ = ["still_kernels", "moving_kernels", "addresses", "call", "ENTRY_SIGNATURE"]

#: the entries' argument types: kind, lo, hi, the instance's arguments, the level's variables, the arity
ENTRY_SIGNATURE = (types.int64, types.CPointer(types.float64), types.CPointer(types.float64),
                   types.CPointer(types.int32), types.int64, types.int64)


@njit_internal(error_model="numpy", no_cfunc_wrapper=False)
def still_kernels(kind, lo, hi, a, nv, na):
    """1 if the instance ``a`` (``na`` variable indices) of relation ``kind`` (SYM to POSE),
    contracted in place in the bounds ``lo``, ``hi`` (``nv`` each), kept a solution; 0 if it
    found an empty domain (``kernels.contract_still``)."""
    return 1 if contract_still(kind, carray(lo, nv), carray(hi, nv), carray(a, na)) else 0


@njit_internal(error_model="numpy", no_cfunc_wrapper=False)
def moving_kernels(kind, lo, hi, a, nv, na):
    """As :func:`still_kernels`, for the relations of a moving group: MOTION, MOTION_MOD, SHAVE (any
    other kind is left as it is, 1: the loops send the still relations to :func:`still_kernels`)."""
    L, H, A = carray(lo, nv), carray(hi, nv), carray(a, na)
    if kind == MOTION:
        return 1 if motion_step(L, H, A) else 0
    if kind == MOTION_MOD:
        return 1 if motion_step_mod(L, H, A) else 0
    if kind == SHAVE:
        return 1 if shave(L, H, A) else 0
    return 1


_ADDRESSES: dict = {}


def _address(entry) -> int:
    """The address of numba's C wrapper of ``entry`` (compiled, or loaded from the cache, once)."""
    if entry not in _ADDRESSES:
        entry.compile(ENTRY_SIGNATURE)
        cres = entry.overloads[ENTRY_SIGNATURE]
        _ADDRESSES[entry] = cres.library.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name)
    return _ADDRESSES[entry]


def addresses(moving: bool = False) -> np.ndarray:
    """The addresses the propagation loops call: ``[still]``, or ``[still, moving]`` with
    ``moving`` (a still group compiles no motion or shaving kernel)."""
    found = [_address(still_kernels)] + ([_address(moving_kernels)] if moving else [])
    return np.array(found, np.int64)


def _is_vector(t, dtype) -> bool:
    return isinstance(t, types.Array) and t.ndim == 1 and t.layout == "C" and t.dtype == dtype


@intrinsic
def call(typingctx, address, kind, lo, hi, a):
    """Whether the kernel entry at ``address`` (one of :func:`addresses`) kept a solution when it
    contracted the instance ``a`` of relation ``kind`` in ``lo``, ``hi``: the entry called through
    its address, not linked into the caller. Contiguous vectors only (their data is passed as a
    pointer and a length); any other address crashes the process."""
    if not (isinstance(address, types.Integer) and isinstance(kind, types.Integer) and _is_vector(lo, types.float64)
            and _is_vector(hi, types.float64) and _is_vector(a, types.int32)):
        return None

    def codegen(context, builder, signature, args):
        addr, k, lo_v, hi_v, a_v = args
        arrays = [context.make_array(t)(context, builder, value=v) for t, v in zip(signature.args[2:], (lo_v, hi_v, a_v))]
        i64 = ir.IntType(64)
        fnty = ir.FunctionType(i64, [i64] + [x.data.type for x in arrays] + [i64, i64])
        fn = builder.inttoptr(context.cast(builder, addr, signature.args[0], types.int64), fnty.as_pointer())
        nv = cgutils.unpack_tuple(builder, arrays[0].shape, 1)[0]
        na = cgutils.unpack_tuple(builder, arrays[2].shape, 1)[0]
        code = builder.call(fn, [context.cast(builder, k, signature.args[1], types.int64)]
                            + [x.data for x in arrays] + [nv, na])
        return builder.icmp_signed("!=", code, ir.Constant(i64, 0))

    return types.boolean(address, kind, lo, hi, a), codegen
