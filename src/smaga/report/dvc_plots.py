"""An HTML template for `dvc plots show --html-template` that draws with no network (`make plots`).

DVC's own page loads Vega, Vega-Lite and Vega-Embed from a CDN, so on a cluster node or behind a firewall it
shows empty boxes. This template carries the three libraries inline (vl-convert's bundle, which exposes them
as the globals DVC's per-plot scripts call) and leaves out DVC's `{scripts}` placeholder, where those CDN tags
would go; `{plot_divs}` is where DVC puts each plot. One file, about 1 MB, rebuilt by `make plots`.

    python -m smaga.report.dvc_plots build/dvc_plots.html
    dvc plots show --html-template build/dvc_plots.html -o reports/plots
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from smaga.errors import SmagaError
from smaga.io.atomic import write_text

PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
{refresh_tag}
<title>smaga: dvc plots</title>
<script>
@BUNDLE@
</script>
<style>body { font-family: sans-serif; } table { border-spacing: 15px; }</style>
</head>
<body>
{plot_divs}
</body>
</html>
"""


def template() -> str:
    """The page, with the Vega libraries inline."""
    try:
        import vl_convert
    except ImportError:
        raise SmagaError("vl-convert-python is not installed (pip install -e '.[dev]')") from None
    bundle = vl_convert.javascript_bundle()
    for placeholder in ("{plot_divs}", "{scripts}", "{refresh_tag}"):
        if placeholder in bundle:  # DVC fills placeholders by plain replacement, inside the script too
            raise SmagaError(f"vl-convert's bundle holds DVC's placeholder {placeholder}")
    # a literal </script> inside the bundle would end the inline script early
    bundle = bundle.replace("</script", "<\\/script")
    return PAGE.replace("@BUNDLE@", bundle)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="where to write the template")
    args = parser.parse_args(argv)
    try:
        write_text(args.out, template())
    except SmagaError as err:
        print(f"smaga.report.dvc_plots: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
