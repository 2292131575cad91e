"""Scenarios: the frozen configuration records, motion laws, the loader (the one reader of
YAML), its JSON Schema and the registry of allowed names."""
