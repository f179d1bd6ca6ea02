"""Research probes, apart from the product: each one asks a question of a trained model or of a stage's rule,
usually against a synthetic subject's ground truth, and prints what it measured.

Each experiment is a module with its own dataclass `Config` (its options, parsed from its own flags) and a
`main(argv)`, run by `smaga experiment <name> [flags] [pipeline overrides]` (`smaga experiment` lists them;
the registry is smaga.experiments.cli). They read the stages' public APIs only (`from smaga.<stage> import
...`) and write nothing the pipeline reads; what one found is recorded in docs/experiments/.
"""
