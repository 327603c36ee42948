"""The one numba decorator of the physics core, with its compile cache outside the source tree.

``NUMBA_CACHE_DIR`` must be set before numba is first imported; the default keeps the cache
in ``${XDG_CACHE_HOME:-~/.cache}/rail_mem_sim/numba`` so that no cache file lands in the
checkout (``env.sh`` exports the same path).
"""
from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("NUMBA_CACHE_DIR", str(
    Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "rail_mem_sim" / "numba"))

import numba  # noqa: E402  (after the cache location is set)

#: Compiled and cached; IEEE division (``x / 0`` is inf, no exception: zero pivots are found
#: by their callers' checks and reported by return code).
jit = numba.njit(cache=True, nogil=True, error_model="numpy")
