"""
Subnormal numbers flushed to zero inside the compiled kernels (x86 MXCSR FTZ + DAZ).

A quantity that decays geometrically towards zero -- a stand rate held by pivot friction, a
fractional memory fed zeros -- passes through the subnormal range (below 2.2e-308), where every
x86 floating-point operation on it costs ~100 cycles instead of ~4. Measured here: the stand
resting against friction with rates near 1e-322 made one 20 ms plant step cost 135 us instead
of 14 us. The plant and controller kernels therefore run with flush-to-zero and
denormals-are-zero set for their own duration (`flush_subnormals` at entry, `restore` at
exit) on the calling thread, whichever path calls them (node, Stand, batch evaluator), so the
graph and the batch evaluator compute the same numbers. Values this small carry no physics.

On other architectures both functions do nothing (numbers stay IEEE gradual underflow).
"""
import platform

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

# MXCSR bits: FTZ (15) flushes subnormal results, DAZ (6) reads subnormal inputs as zero.
FTZ_DAZ = (1 << 15) | (1 << 6)
X86 = platform.machine().lower() in ('x86_64', 'amd64', 'i386', 'i686')


@intrinsic
def _swap_mxcsr(typingctx, value):
    """Load `value` into MXCSR and return the previous MXCSR (stmxcsr, then ldmxcsr)."""
    def codegen(context, builder, signature, args):
        i32 = ir.IntType(32)
        slot = cgutils.alloca_once(builder, i32)
        fnty = ir.FunctionType(ir.VoidType(), [slot.type])
        store = cgutils.get_or_insert_function(builder.module, fnty, 'llvm.x86.sse.stmxcsr')
        load = cgutils.get_or_insert_function(builder.module, fnty, 'llvm.x86.sse.ldmxcsr')
        builder.call(store, [slot])
        old = builder.load(slot)
        builder.store(builder.trunc(args[0], i32), slot)
        builder.call(load, [slot])
        return builder.zext(old, ir.IntType(64))
    return types.int64(types.int64), codegen


if X86:
    @njit(cache=True)
    def flush_subnormals():
        """Set FTZ and DAZ on this thread; return the previous MXCSR for `restore`."""
        old = _swap_mxcsr(0x1F80)        # read (and load the power-on default for a moment)
        _swap_mxcsr(old | FTZ_DAZ)
        return old

    @njit(cache=True)
    def restore(old):
        """Put back the MXCSR that `flush_subnormals` returned."""
        _swap_mxcsr(old)
else:                                    # pragma: no cover - not x86
    @njit(cache=True)
    def flush_subnormals():
        """Do nothing (not x86); return 0."""
        return 0

    @njit(cache=True)
    def restore(old):
        """Do nothing (not x86)."""
        return None
