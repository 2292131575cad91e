"""Scenarios: the frozen configuration records, motion laws, the loader (the one reader of YAML) and the registry of allowed names."""
