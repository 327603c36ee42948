"""Where the package's data lives: beside the package in a checkout, else in its installed share.

A colcon/ament install copies ``config/`` and ``msg_defs/msg`` into
``share/rail_mem_sim/``; a checkout (and a ``--symlink-install``) has them at the top of the
repository. Every reader of shipped files goes through :func:`share_path`.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

PACKAGE = 'rail_mem_sim'
_CHECKOUT = Path(__file__).resolve().parent.parent


def share_candidates(*parts: str) -> list[Path]:
    """Folders that may hold ``parts``: the checkout, then each installed prefix's share."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    return [_CHECKOUT.joinpath(*parts)] + [
        Path(prefix, 'share', PACKAGE, *parts) for prefix in [*prefixes, sys.prefix]]


def share_path(*parts: str) -> Path:
    """The first existing ``parts`` (e.g. ``'config'``) of :func:`share_candidates`.

    Raises
    ------
    FileNotFoundError
        Naming every place that was looked at.
    """
    candidates = share_candidates(*parts)
    for path in candidates:
        if path.exists():
            return path
    raise FileNotFoundError(f'{"/".join(parts)} of {PACKAGE} not found in any of: '
                            + ', '.join(map(str, candidates)))
