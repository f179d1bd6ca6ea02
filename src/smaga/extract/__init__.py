"""`smaga extract`: videos, image folders and public dataset layouts -> the prepared-subject layout.

The public API: the source kinds and mask methods it reads (`SOURCES`, `MASK_METHODS`). What it hands on is
the prepared subject on disk (smaga.io.subject), read by every later stage.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.extract.config import MASK_METHODS, SOURCES

__all__, __getattr__ = lazy_exports(__name__, {
    "config": ("MASK_METHODS", "SOURCES"),
})
