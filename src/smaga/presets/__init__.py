"""Every synthetic preset through the same stages as the main pipeline (pipelines/presets/dvc.yaml)."""
