"""The Hydra application ``python -m lfd``: the CLI (:mod:`.cli`), the config schema (:mod:`.config`), the one
flow module (:mod:`.flow`) with its steps (:mod:`.steps`), the run summary and timing (:mod:`.summary`), the
MCAP run log (:mod:`.runlog`), the green light (:mod:`.confirm`), ``stage=library`` and the figures.

Plugins never import this package.
"""
