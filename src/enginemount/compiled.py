"""Helpers for the compiled (numba) kernels.

:func:`stack_array` gives a right-hand side scratch space without a heap allocation: a
float64 array of a size fixed at compile time, on the stack of the compiled function that
calls it. Its contents start undefined and it must not outlive that call.
"""

from __future__ import annotations

from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def _stack_pointer(typingctx, size):
    """A pointer to ``size`` float64 allocated once in the calling function's entry block."""
    if not isinstance(size, types.IntegerLiteral):
        return None
    count = size.literal_value

    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.float64), size=count)

    return types.CPointer(types.float64)(size), codegen


@njit(cache=True, inline="always")
def stack_array(size):  # type: ignore[no-untyped-def]
    """A float64 array of ``size`` elements on the stack; ``size`` must be a compile-time constant."""
    return carray(_stack_pointer(size), size)


#: Offsets and counts are masked with this (a no-op for any real size) so that the compiler
#: knows they are non-negative: an index it cannot prove non-negative gets numba's wrap-around
#: handling for negative indices, which costs a compare and a select per access and blocks
#: vectorisation.
_NON_NEGATIVE = (1 << 40) - 1


@njit(cache=True, inline="always")
def non_negative(k):  # type: ignore[no-untyped-def]
    """``k`` (an offset or count, known to be >= 0) in a form the compiler can prove >= 0."""
    return k & _NON_NEGATIVE
