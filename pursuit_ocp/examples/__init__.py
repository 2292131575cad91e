"""The shipped examples, as package data: the paper's scenarios (``scenarios/*.yaml``) and
sweeps (``sweeps/*.yaml``, bases in ``sweeps/bases/``). Name one on the command line as
``example:NAME`` (``pursuit-solve --list-examples``); :mod:`pursuit_ocp.scenario.examples`
resolves the names. The repository's top-level ``scenarios/`` and ``sweeps/`` point here."""
