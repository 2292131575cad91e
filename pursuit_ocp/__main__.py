"""``python -m pursuit_ocp`` runs ``pursuit-solve``."""

from .cli.solve import entry_point

entry_point()
