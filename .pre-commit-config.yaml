# Lint, format and type checks before each commit. Once per clone, in the project's environment:
#   . .venv/bin/activate && pre-commit install
# The hooks are local: they run the ruff and mypy of the active environment (the `dev` extra, which
# `test` includes), with the settings of pyproject.toml, so that nothing is downloaded and the
# versions are those CI uses. `pre-commit run --all-files` checks the whole tree.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
        files: ^(lfd|plugins|tests)/
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: system
        types_or: [python, pyi]
        files: ^(lfd|plugins|tests)/
      - id: mypy
        name: mypy
        # the packages of [tool.mypy] in pyproject.toml, whatever files changed
        entry: mypy
        language: system
        types_or: [python, pyi]
        files: ^(lfd|plugins)/
        pass_filenames: false
