"""The loops' per-tick arithmetic, compiled (numba): one call per law instead of ~20 numpy
calls on 2- to 25-element arrays, whose dispatch, not arithmetic, was the 5 kHz cost. One
module per loop (`impedance`, `position`, `torque`, `velocity`, `current`) and the outer
loops' shared breadcrumb reference (`breadcrumb`).

Each kernel is the equation block of its system's docstring, written element by element in
the same operation order as the numpy it replaces, so the results are bit-identical (IEEE
+ - * / and sqrt are exact; numba contracts nothing without fastmath; sin and cos match
numpy's here, checked by `tests/unit/test_multiloop_kernels.py`). numpy's tanh does not match
libm's in the last bit, so the VelocityLoop passes numpy's tanh in. Parameters arrive as
rows of one 2-D array per system (`p[ROW, joint]`); states as one vector per system. Every
row and field is read by name, from the field sets of `r2_drake/layout.py` that the systems
build the tables and size the states with.

No compiled function calls one defined in another file: numba's cache (in `__pycache__`, or
`NUMBA_CACHE_DIR`) checks only the file that defines a cached function, so a kernel inlining
a function from another file would keep running that function's old code after an edit
there. So each module carries the small helpers it calls (`_clip`), and the ImpedanceLoop
and PositionLoop call `breadcrumb.breadcrumb_reference` from Python, before their own law,
rather than from inside it (one more dispatch per tick, about a microsecond). The field
numbers are globals, which numba freezes into that cache as well: each module ends with
`layout.recompile_if_stale`, which recompiles its kernels when `layout.py`'s field sets
have changed since they were cached.
"""

import numba

JIT = numba.njit(cache=True, nogil=True)
"""The kernels' decorator: compiled once, cached on disk, without the GIL."""
