"""`smaga extract`: videos, image folders and public dataset layouts -> the prepared-subject layout.

The public API: the source kinds and mask methods it reads (`SOURCES`, `MASK_METHODS`), and the shaped SMPL
body of a user's model file (`shaped_smpl`, `SMPL_JOINTS`: the body template's SMPL source). What it hands on is
the prepared subject on disk (smaga.io.subject), read by every later stage.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.extract.config import MASK_METHODS, SOURCES
    from smaga.extract.smpl import SMPL_JOINTS, shaped_smpl

__all__, __getattr__ = lazy_exports(__name__, {
    "config": ("MASK_METHODS", "SOURCES"),
    "smpl": ("SMPL_JOINTS", "shaped_smpl"),
})
