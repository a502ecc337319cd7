"""The Hydra application ``python -m lfd``, its spine at the top: the CLI (:mod:`.cli`, ``--help``: :mod:`.help`,
sweeps: :mod:`.sweep`), the config schema and its checks (:mod:`.config`, :mod:`.config_checks`), the typed
``Run`` (:mod:`.run`, a leaf), what ``stage=`` runs (:mod:`.perform`), the one flow module (:mod:`.flow`) with its
steps (:mod:`.steps`) and its online phase (:mod:`.online`; what perception saw: :mod:`.perceived`), the run
summary and timing (:mod:`.summary`, the online part typed in :mod:`.online_summary`), logging (:mod:`.logs`) and
the exit statuses and stopping (:mod:`.stopping`).

Below: the other stages (:mod:`.commands`), the run log (:mod:`.runlog`), the green light and the operator
console (:mod:`.console`) and the figures (:mod:`.figures`).

Plugins never import this package.
"""
