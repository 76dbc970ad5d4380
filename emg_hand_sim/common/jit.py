"""How the package's numerical kernels are compiled (numba): to machine code cached on
disk, with numpy's error model. A division by zero then gives inf or nan, which the
simulator's state check (``dynamics.runaway_joint``) turns into a reset, instead of a
test and a Python exception at every division, which keeps numba from optimising the
loops (the contact kernel runs about a fifth faster without them)."""
import numba

#: The decorator of a kernel.
kernel = numba.njit(cache=True, error_model="numpy")
#: The decorator of a small kernel inlined into its callers.
inline_kernel = numba.njit(cache=True, error_model="numpy", inline="always")
