"""The suite runs every compiled kernel from the first call (where numba is the backend), so
that a test of a kernel meets the kernel whatever ran before it; the start in numpy of a
fresh process (:func:`hbgear._backend.use_compiled`) has its own tests, in subprocesses."""
from hbgear import _backend

_backend.compile_now()
