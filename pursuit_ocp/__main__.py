"""``python -m pursuit_ocp`` runs ``pursuit-solve``."""
from .cli import entry_point

entry_point()
