"""`smaga <stage> [hydra overrides]`: one verb per pipeline stage.

Two ways to get a config:
  smaga synth subject=skirt_long profile=tiny     Hydra composes conf/ (multirun and launchers work: -m)
  smaga synth --params params.yaml [key=value]    run from a composed params file (what dvc.yaml does, so
                                                  `dvc exp run -S ...` edits reach the stage)
  smaga synth --params params.yaml --preset dress the same on a preset of `presets.subjects` (make presets)

  smaga animate motion=spin methods=[smad,c0,lbs] camera=orbit   trained avatars driven by a new motion
                                                  (short for animate.motion=..., docs/animate.md)

The stage verbs live in smaga.stages; the tools below parse their own arguments:
  smaga bench render [--json]                     the renderer's benchmark
  smaga experiment [NAME [args]]                  the research probes (no NAME: the list)
  smaga results [--check]                         the README's results table from the committed metrics
"""

from __future__ import annotations

import dataclasses
import sys

from smaga.animate.config import AnimateConfig
from smaga.config import compose, conf_dir, load_params, to_yaml, validate
from smaga.errors import SmagaError
from smaga.stages import STAGES, resolve, run_stage

__all__ = ["STAGES", "TOOLS", "main", "run_stage"]  # run_stage, STAGES: re-exported for the tests' use

# verbs with their own argparse front end (not config driven)
TOOLS: dict[str, str] = {
    "bench": "smaga.bench.cli:main",  # benchmarks of the renderer
    "export-capture": "smaga.extract.capture:main",  # a prepared subject as a capture (mp4, masks, poses)
    "experiment": "smaga.experiments.cli:main",  # research probes, each with its own config (`smaga experiment`)
    "results": "smaga.results:main",  # the README's results table from the committed metrics
}


def _hydra_stage(verb: str, args: list[str]) -> None:
    import hydra

    @hydra.main(version_base="1.3", config_path=str(conf_dir()), config_name="config")
    def app(raw) -> None:
        try:
            run_stage(verb, validate(raw, source="conf/"))
        except SmagaError as err:
            print(f"smaga {verb}: error: {err}", file=sys.stderr)
            sys.exit(2)

    sys.argv = [f"smaga-{verb}", *args]
    app()


# `smaga animate`'s short keys: every key of the animate group, typed without its `animate.` prefix
ANIMATE_KEYS = tuple(f.name for f in dataclasses.fields(AnimateConfig))


def animate_aliases(args: list[str]) -> list[str]:
    """`motion=spin` -> `animate.motion=spin`, `method=lbs` -> `animate.methods=[lbs]`; other arguments as given."""
    out = []
    for arg in args:
        key, eq, value = arg.partition("=")
        if eq and key == "method":
            out.append(f"animate.methods=[{value}]")
        elif eq and key in ANIMATE_KEYS:
            out.append(f"animate.{key}={value}")
        else:
            out.append(arg)
    return out


def _option(args: list[str], flag: str) -> tuple[str, list[str]]:
    """The value after `flag` and the other arguments."""
    i = args.index(flag)
    if i + 1 >= len(args) or args[i + 1].startswith("--"):
        raise SmagaError(f"{flag} needs a value")
    return args[i + 1], args[:i] + args[i + 2 :]


def _usage() -> str:
    verbs = ", ".join(["params", *STAGES, *TOOLS])
    return f"usage: smaga <verb> [--params FILE] [overrides]\nverbs: {verbs}\n" + (__doc__ or "")


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(_usage())
        return
    verb, args = argv[0], argv[1:]
    if verb == "animate":
        args = animate_aliases(args)
    try:
        if verb == "params":
            sys.stdout.write(to_yaml(compose(args)))
        elif verb in TOOLS:
            resolve(TOOLS[verb])(args)
        elif verb not in STAGES:
            raise SmagaError(f"unknown verb '{verb}'; known: {', '.join(['params', *STAGES, *TOOLS])}")
        elif "--params" in args:
            path, args = _option(args, "--params")
            preset, args = _option(args, "--preset") if "--preset" in args else (None, args)
            run_stage(verb, load_params(path, args, preset))
        elif "--preset" in args:
            raise SmagaError("--preset needs --params FILE (Hydra mode takes subject=NAME)")
        else:
            _hydra_stage(verb, args)
    except SmagaError as err:
        print(f"smaga {verb}: error: {err}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
