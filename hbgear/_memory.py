"""The memory budget of one computation: refuse sizes whose arrays cannot fit.

The harmonic-balance engines build dense arrays whose size grows with the
square of the number of harmonics (the Jacobian of the unknowns, the Hill
matrices, the Fourier derivative matrix) and with the product of harmonics and
samples (the AFT tables); the time integration stores its samples.  A size that
asks for more than :func:`memory_limit` is refused up front, with a
``ValueError`` naming the argument, its value and the estimate, instead of
failing inside numpy (or swapping the machine to a halt).

The limit is ``MEMORY_FRACTION`` of the machine's physical memory (read with
:func:`os.sysconf`), or ``MEMORY_LIMIT_FALLBACK`` where the system does not tell;
the environment variable ``HBGEAR_MEMORY_LIMIT`` (bytes, or a number with a
``K``, ``M``, ``G`` or ``T`` suffix) replaces it.
"""
from __future__ import annotations

import os

# Half the physical memory: the estimates count the dominant arrays only (their copies,
# numpy's temporaries and the other processes of the machine need the rest).
MEMORY_FRACTION = 0.5
# Where os.sysconf cannot give the physical memory (Windows, some containers): a laptop's
# worth, 4 GiB.
MEMORY_LIMIT_FALLBACK = 4 * 1024 ** 3
MEMORY_LIMIT_ENV = "HBGEAR_MEMORY_LIMIT"
_SUFFIXES = {"K": 1024, "M": 1024 ** 2, "G": 1024 ** 3, "T": 1024 ** 4}


def physical_memory():
    """The machine's physical memory in bytes, or None when the system does not say."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None
    if pages <= 0 or size <= 0:
        return None
    return int(pages) * int(size)


def memory_limit():
    """The largest estimate (bytes) a computation may ask for.

    Returns
    -------
    int
        ``HBGEAR_MEMORY_LIMIT`` when set, else ``MEMORY_FRACTION`` of
        :func:`physical_memory`, else ``MEMORY_LIMIT_FALLBACK``.

    Raises
    ------
    ValueError
        When ``HBGEAR_MEMORY_LIMIT`` is set but not a positive size.
    """
    text = os.environ.get(MEMORY_LIMIT_ENV, "").strip()
    if text:
        scale = _SUFFIXES.get(text[-1].upper(), 1)
        number = text[:-1] if text[-1].upper() in _SUFFIXES else text
        try:
            value = float(number) * scale
        except ValueError:
            value = -1.0
        if not value > 0:
            raise ValueError(f"{MEMORY_LIMIT_ENV} must be a positive size in bytes (or with a "
                             f"K, M, G, T suffix), got {text!r}")
        return int(value)
    total = physical_memory()
    return MEMORY_LIMIT_FALLBACK if total is None else int(MEMORY_FRACTION * total)


def format_bytes(n):
    """``n`` bytes as a short human-readable string (``"781 GiB"``)."""
    n = float(n)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.3g} TiB"   # pragma: no cover


def check_memory(name, value, estimate, what):
    """Raise a ValueError naming ``name=value`` when ``estimate`` bytes exceed the limit.

    Parameters
    ----------
    name : str
        The argument responsible (``"harmonics"``, ``"samples"``, ``"periods"``, ...).
    value : object
        Its value.
    estimate : float
        The bytes the arrays of the computation would take.
    what : str
        Which arrays the estimate counts (for the message).

    Raises
    ------
    ValueError
    """
    limit = memory_limit()
    if estimate > limit:
        raise ValueError(f"{name}={value!r} asks for about {format_bytes(estimate)} ({what}), "
                         f"more than the memory limit of {format_bytes(limit)} "
                         f"({MEMORY_FRACTION:g} of the machine's memory; set "
                         f"{MEMORY_LIMIT_ENV} to change it): lower {name}")


__all__ = ["MEMORY_FRACTION", "MEMORY_LIMIT_ENV", "MEMORY_LIMIT_FALLBACK", "check_memory",
           "format_bytes", "memory_limit", "physical_memory"]
