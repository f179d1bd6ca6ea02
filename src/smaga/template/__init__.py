"""The body template: a naked mesh with skinning weights on the subject's skeleton, fitted from its pose file.

The public API: `BodyTemplate` (with `posed`), `read_template(template_file(cfg.paths.template(subject)), J)`
(written by `smaga template`), and `fit_anny`, the fit itself.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.template.anny_fit import fit_anny
    from smaga.template.body import BodyTemplate, read_template, template_file

__all__, __getattr__ = lazy_exports(__name__, {
    "anny_fit": ("fit_anny",),
    "body": ("BodyTemplate", "read_template", "template_file"),
})
