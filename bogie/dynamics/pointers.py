"""Raw data pointers of arrays inside compiled code, for calling system functions.

System functions take plain ``double*`` arguments (see :mod:`bogie.dynamics.system`): passing
numba array structs through a function pointer costs reference counting and struct building on
every call, about a third of the cost of the bogie's vector field.
"""

from __future__ import annotations

from typing import Any

from numba import types
from numba.extending import intrinsic


@intrinsic
def data_pointer(typingctx: Any, array: Any) -> Any:
    """``double*`` to the first element of a contiguous array."""
    signature = types.CPointer(array.dtype)(array)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        return context.make_array(sig.args[0])(context, builder, args[0]).data

    return signature, codegen


@intrinsic
def row_pointer(typingctx: Any, matrix: Any, row: Any) -> Any:
    """``double*`` to row ``row`` of a C-contiguous 2-D array (no view is built)."""
    signature = types.CPointer(matrix.dtype)(matrix, types.intp)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        array = context.make_array(sig.args[0])(context, builder, args[0])
        columns = builder.extract_value(array.shape, 1)
        offset = builder.mul(args[1], columns)
        return builder.gep(array.data, [offset])

    return signature, codegen
