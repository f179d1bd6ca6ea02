"""`smaga bench render [--json] [--n ...] [--sizes ...] [--repeats R] [--threads T]` and
`smaga bench headroom [--modes A,B] [--epochs E] [--threads T] [--json] [overrides ...]` and
`smaga bench warp [--stride S] [--iterations I] [--threads T] [--json] [overrides ...]` and
`smaga bench pgi [--rows learned,truth,started] [--iterations I] [--frontier [--grid RULE=V,...]] [--threads T]
[--json] [overrides ...]` and `smaga bench distill [--grid RULE=V,...] [--threads T] [--json] [overrides ...]`."""

from __future__ import annotations

import argparse
import json
import sys

from smaga.errors import SmagaError


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="smaga bench", description="micro-benchmarks of the hot kernels")
    sub = p.add_subparsers(dest="what", required=True)
    r = sub.add_parser("render", help="Gaussian rasterizer: a training step, C++ vs pure torch")
    r.add_argument("--n", type=int, nargs="+", default=[2000, 10000, 40000], help="Gaussian counts")
    r.add_argument("--sizes", type=int, nargs="+", default=[128, 256], help="square image sizes (pixels)")
    r.add_argument("--repeats", type=int, default=7, help="timed steps of the C++ backend (median reported)")
    r.add_argument("--torch-repeats", type=int, default=3, help="timed steps of the slow pure-torch baseline")
    r.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    r.add_argument("--seed", type=int, default=0, help="scene seed")
    r.add_argument("--json", action="store_true", help="print one JSON list instead of a table")
    h = sub.add_parser("headroom", help="a trained SMAD model's nodes on the ground-truth motion (synthetic subjects)")
    h.add_argument("--modes", default="model,gt,gt_body,gt_garment", help="motions scored, comma-separated; MODE@s moves the nodes the share s toward the ground truth")
    h.add_argument("--epochs", type=int, default=6, help="appearance refit passes over the training frames")
    h.add_argument("--k", type=int, default=8, help="ground-truth vertices each node follows")
    h.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    h.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    h.add_argument("overrides", nargs="*", help="config overrides, e.g. paths.root=DIR subject=skirt_long")
    w = sub.add_parser("warp", help="a trained 4D NeRF's warp against the ground-truth motion (synthetic subjects)")
    w.add_argument("--stride", type=int, default=6, help="every k-th training view is scored")
    w.add_argument("--iterations", type=int, default=600, help="Adam steps of the residual fitted to the truth")
    w.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    w.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    w.add_argument("overrides", nargs="*", help="config overrides, e.g. paths.root=DIR subject=skirt_long")
    g = sub.add_parser("pgi", help="PGI's figures with the 4D NeRF's residual fitted to the ground truth's motion and "
                       "frozen, beside the learned one (synthetic subjects; trains one 4D NeRF per row)")
    g.add_argument("--rows", default="learned,truth",
                   help="learned (the pipeline's path), truth (the residual fitted to the ground truth, then frozen)"
                   " and/or started (fitted, then trained), comma-separated")
    g.add_argument("--iterations", type=int, default=600, help="Adam steps of the residual fitted to the truth")
    g.add_argument("--frontier", action="store_true", help="also sweep each row's model through distill's rules")
    g.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    g.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    d = sub.add_parser("distill", help="the distillation's coverage-precision frontier on a trained 4D NeRF "
                       "(synthetic subjects): every combination of distill's shares, scored against the ground truth")
    d.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    d.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    for q in (g, d):
        q.add_argument("--grid", action="append", default=[], metavar="RULE=V1,V2",
                       help="values of one of distill's rules to sweep (repeatable; replaces that rule's default "
                       "values): threshold, shell, carve_fraction, hidden_fraction, silhouette_fraction")
        q.add_argument("overrides", nargs="*", help="config overrides, e.g. paths.root=DIR subject=skirt_long")
    return p


def _configured(args: argparse.Namespace):
    """The composed config of a bench's overrides, with torch's threads set (`--threads` checked first)."""
    from smaga.config import compose
    from smaga.runtime import configure_torch

    if args.threads <= 0:
        raise SmagaError(f"bench {args.what}: --threads must be positive")
    cfg = compose(args.overrides)
    configure_torch(args.threads, cfg.device)
    return cfg


def _print_json(res) -> None:
    json.dump(res, sys.stdout, indent=1)
    sys.stdout.write("\n")


def _print_frontier(res: dict, indent: str = "") -> None:
    """A sweep's default and its frontier rows, one line each."""
    def line(r: dict) -> str:
        return (f"coverage {r['coverage']:.3f}  precision {r['precision']:.3f}  ({r['n_gaussians']} Gaussians)"
                + ("  meets the bar" if r["meets_bar"] else ""))

    rows = res["rows"]
    print(f"{indent}distill's defaults: {line(res['default'])}")
    print(f"{indent}frontier of {len(rows)} settings ({sum(r['meets_bar'] for r in rows)} meet the bar):")
    keys = [k for k in rows[0] if k not in ("coverage", "precision", "n_gaussians", "meets_bar", "frontier")]
    for r in sorted((r for r in rows if r["frontier"]), key=lambda r: r["coverage"]):
        print(f"{indent}  " + " ".join(f"{k} {r[k]:g}" for k in keys) + f": {line(r)}")


def distill(args: argparse.Namespace) -> None:
    from smaga.bench.frontier import parse_grid, run

    grid = parse_grid(args.grid)
    cfg = _configured(args)
    res = run(cfg, grid)
    if args.json:
        return _print_json(res)
    print(f"{cfg.subject.name}: distill's rules on the committed 4D NeRF, PGI figures at the canonical frame")
    _print_frontier(res)


def pgi(args: argparse.Namespace) -> None:
    from smaga.bench.frontier import parse_grid
    from smaga.bench.pgi import run

    if args.grid and not args.frontier:
        raise SmagaError("bench pgi: --grid needs --frontier")
    grid = parse_grid(args.grid) if args.frontier else None
    cfg = _configured(args)
    res = run(cfg, [r for r in args.rows.split(",") if r], args.iterations, grid=grid)
    if args.json:
        return _print_json(res)
    print(f"{cfg.subject.name}: PGI at the canonical frame, the 4D NeRF's residual learned or fitted to the ground "
          "truth and frozen")
    for name, r in res.items():
        fit = (f"  truth fit {r['truth_fit_median_cm']:.1f} / {r['truth_fit_p90_cm']:.1f} cm"
               if "truth_fit_median_cm" in r else "")
        print(f"{name:>8}: coverage {r['coverage_gaussians']:.3f}  precision {r['precision_gaussians']:.3f}"
              f"  IoU {r['silhouette_iou']:.3f}  rays within 3 cm {r.get('depth_within', float('nan')):.3f}"
              f" (garment {r.get('depth_within_garment', float('nan')):.3f})  residual moved"
              f" {r['residual_moved_cm']:.2f} cm  {r['train_seconds']:.0f} s{fit}")
        print(f"{'':>8}  objective on 32 shared batches: rgb {r['objective_rgb']:.5f}  alpha {r['objective_alpha']:.5f}"
              f"  total {r['objective_total']:.5f}")
        print(f"{'':>8}  warp error (cm, median / p90, every 6th view): garment {r['warp_garment_median_cm']:.1f} /"
              f" {r['warp_garment_p90_cm']:.1f}  body {r['warp_body_median_cm']:.1f} / {r['warp_body_p90_cm']:.1f}")
        if "frontier" in r:
            _print_frontier(r["frontier"], " " * 10)


def warp(args: argparse.Namespace) -> None:
    import torch

    from smaga.bench.warp import run

    cfg = _configured(args)
    torch.manual_seed(0)
    res = run(cfg, args.stride, args.iterations)
    if args.json:
        return _print_json(res)
    print(f"{cfg.subject.name}: ground-truth vertices carried to the canonical frame, distance to their canonical "
          "position (cm), median / p90")
    for part, rows in res.items():
        cells = "  ".join(f"{k} {r['median_cm']:5.1f} / {r['p90_cm']:5.1f}" for k, r in rows.items())
        print(f"{part:>8}: {cells}")


def headroom(args: argparse.Namespace) -> None:
    import torch

    from smaga.bench.headroom import SPLITS, run

    if args.epochs <= 0 or args.k <= 0 or args.threads <= 0:
        raise SmagaError("bench headroom: --epochs, --k and --threads must be positive")
    cfg = _configured(args)
    torch.manual_seed(0)
    res = run(cfg, [m for m in args.modes.split(",") if m], args.epochs, args.k)
    if args.json:
        return _print_json(res)
    nodes = res.pop("nodes")
    print(f"{int(nodes['total'])} nodes, {int(nodes['garment'])} on the garment; PSNR (dB), difference to `model`; "
          "median node error on test_pose (mm)")
    base = res.get("model")
    for mode, row in res.items():
        cells = [f"{s} {row[s]:6.2f}" + (f" ({row[s] - base[s]:+.2f})" if base and mode != "model" else "")
                 for s in SPLITS if s in row]
        g, b = (row.get(f"test_pose_{k}_mm", float("nan")) for k in ("garment", "body"))
        print(f"{mode:>15}: " + "  ".join(cells) + f"  | garment {g:5.1f} body {b:5.1f}")


def main(argv: list[str]) -> None:
    args = _parser().parse_args(argv)
    if args.what == "headroom":
        return headroom(args)
    if args.what == "warp":
        return warp(args)
    if args.what == "pgi":
        return pgi(args)
    if args.what == "distill":
        return distill(args)
    if min(args.n) <= 0 or min(args.sizes) <= 0 or args.repeats <= 0 or args.torch_repeats <= 0 or args.threads <= 0:
        raise SmagaError("bench render: --n, --sizes, --repeats, --torch-repeats and --threads must be positive")
    from smaga.bench.render import run_cell

    cells = []
    for n in args.n:
        for size in args.sizes:
            cell = run_cell(n, size, args.threads, args.repeats, args.torch_repeats, args.seed)
            cells.append(cell)
            if not args.json:
                print(f"N={n:>6} {size:>4}^2  cpp {cell['median_ms']:8.1f} ms  torch {cell['torch_median_ms']:9.1f} ms"
                      f"  x{cell['speedup_vs_torch']:<6} img {cell['max_abs_image_diff']:.1e}"
                      f"  grad {cell['max_rel_grad_diff']:.1e}  rss {cell['peak_rss_mb']:.0f} MB", flush=True)
    if args.json:
        _print_json(cells)
