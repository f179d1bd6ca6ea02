"""`smaga bench render [--json] [--n ...] [--sizes ...] [--repeats R] [--torch-repeats R] [--threads T] [--seed S]
[--device cpu|cuda]`.

Benchmarks of smaga's hot kernels: the time a piece of the product takes and what it costs in memory, on a
fixed workload. The research probes that score a trained model against the ground truth are experiments
(`smaga experiment`, smaga.experiments).
"""

from __future__ import annotations

import argparse
import json
import sys

from smaga.errors import SmagaError


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="smaga bench", description="benchmarks of smaga's hot kernels: time and "
                                "memory on a fixed workload (the research probes are `smaga experiment`)")
    sub = p.add_subparsers(dest="what", required=True)
    r = sub.add_parser("render", help="Gaussian rasterizer: a training step, C++ vs pure torch")
    r.add_argument("--n", type=int, nargs="+", default=[2000, 10000, 40000], help="Gaussian counts")
    r.add_argument("--sizes", type=int, nargs="+", default=[128, 256], help="square image sizes (pixels)")
    r.add_argument("--repeats", type=int, default=7, help="timed steps of the C++ backend (median reported)")
    r.add_argument("--torch-repeats", type=int, default=3, help="timed steps of the slow pure-torch baseline")
    r.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    r.add_argument("--seed", type=int, default=0, help="scene seed")
    r.add_argument("--device", choices=("cpu", "cuda"), default="cpu",
                   help="cpu: the C++ rasterizer against pure torch; cuda: gsplat against the C++ rasterizer")
    r.add_argument("--json", action="store_true", help="print one JSON list instead of a table")
    return p


def render(args: argparse.Namespace) -> None:
    if min(args.n) <= 0 or min(args.sizes) <= 0 or args.repeats <= 0 or args.torch_repeats <= 0 or args.threads <= 0:
        raise SmagaError("bench render: --n, --sizes, --repeats, --torch-repeats and --threads must be positive")
    if args.device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise SmagaError(f"bench render --device cuda: this torch build sees no CUDA device (torch "
                             f"{torch.__version__}); use --device cpu, or run on a GPU machine")
    from smaga.bench.render import run_cell

    cells = []
    for n in args.n:
        for size in args.sizes:
            cell = run_cell(n, size, args.threads, args.repeats, args.torch_repeats, args.seed, args.device)
            cells.append(cell)
            if not args.json:
                print(f"N={n:>6} {size:>4}^2  {cell['backend']} {cell['median_ms']:8.1f} ms  "
                      f"{cell['reference_backend']} {cell['torch_median_ms']:9.1f} ms"
                      f"  x{cell['speedup_vs_torch']:<6} img {cell['max_abs_image_diff']:.1e}"
                      f"  grad {cell['max_rel_grad_diff']:.1e}  rss {cell['peak_rss_mb']:.0f} MB", flush=True)
    if args.json:
        json.dump(cells, sys.stdout, indent=1)
        sys.stdout.write("\n")


def main(argv: list[str]) -> None:
    from smaga.experiments.cli import EXPERIMENTS

    if argv and argv[0] in EXPERIMENTS:  # the probes that lived here until 0429a94
        raise SmagaError(f"'{argv[0]}' is an experiment, not a benchmark: run `smaga experiment {argv[0]} ...` "
                         "(the same flags)")
    args = _parser().parse_args(argv)
    if args.what == "render":
        render(args)
