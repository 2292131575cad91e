# Local hooks only: these machines reach the package registries and nothing else, so hook
# repositories cannot be fetched. The tools come from the project's `dev` extra:
#     pip install -e '.[test,dev]' && pre-commit install
repos:
  - repo: local
    hooks:
      - id: ruff-lint
        name: ruff (lint)
        entry: ruff check
        language: system
        types: [python]
      - id: ruff-format
        name: ruff (format)
        entry: ruff format
        language: system
        types: [python]
      - id: mypy
        name: mypy (the package; strict where public names are defined)
        entry: mypy pursuit_ocp
        language: system
        types: [python]
        pass_filenames: false
      - id: import-layers
        name: import layers (no cycles, no upward imports)
        entry: python -m pytest -q -p no:cacheprovider tests/test_layers.py
        language: system
        types: [python]
        pass_filenames: false
