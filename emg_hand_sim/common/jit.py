"""How the package's numerical kernels are compiled (numba): to machine code cached on
disk, with numpy's error model. A division by zero then gives inf or nan, which the
simulator's state check (``step.runaway_joint``) turns into a reset, instead of a
test and a Python exception at every division, which keeps numba from optimising the
loops (the contact kernel runs about a fifth faster without them)."""
from pathlib import Path

import numba

#: The decorator of a kernel.
kernel = numba.njit(cache=True, error_model="numpy")
#: The decorator of a kernel inlined into its callers (in numba's IR): a small helper, or
#: one of the simulator step's stages, which take records
#: (:mod:`emg_hand_sim.simulator.step`).
inline_kernel = numba.njit(cache=True, error_model="numpy", inline="always")


def refresh_if_stale(dispatcher, *modules) -> None:
    """Drop the disk cache of ``dispatcher`` if one of ``modules`` (those whose kernels
    it calls) changed after it was written. numba checks only the stamp of the kernel's
    own file, and its cached machine code includes the kernels it calls: after an edit
    of one of those, it would run the old code. Uses numba's cache internals; without
    them it does nothing."""
    try:
        index = Path(dispatcher._cache._cache_file._index_path)
        newest = max(Path(m.__file__).stat().st_mtime for m in modules)
        if index.exists() and newest > index.stat().st_mtime:
            dispatcher._cache.flush()
    except (AttributeError, OSError):
        pass


def refresh_module(namespace: dict, *modules) -> None:
    """:func:`refresh_if_stale` for every kernel defined in a module (its ``globals()``),
    against ``modules``, those whose kernels they call."""
    for value in list(namespace.values()):
        if isinstance(value, numba.core.registry.CPUDispatcher) \
                and value.py_func.__module__ == namespace["__name__"]:
            refresh_if_stale(value, *modules)


def bound(dispatcher, args: tuple):
    """``dispatcher``'s machine code for the types of ``args``, compiled (or loaded from
    the cache) now, to be called with arguments of those very types only: without numba's
    dispatch, which types every argument at every call (8-17 us for the simulator step's
    records)."""
    return dispatcher.compile(tuple(dispatcher.typeof_pyval(a) for a in args))
