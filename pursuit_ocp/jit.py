"""Compiled CasADi functions, cached on disk across runs.

CasADi evaluates a Function in its virtual machine (about 7 ns per
instruction here); the same Function generated as C and compiled runs about
ten times faster. Compiling takes seconds, so it is done once per machine:
:func:`compiled` returns the functions from the cache when they are there,
and otherwise (``wait=False``) compiles them in a background thread while
the caller goes on with the virtual machine.

The cache is ``$PURSUIT_OCP_CACHE``, else ``$XDG_CACHE_HOME/pursuit_ocp``,
else ``~/.cache/pursuit_ocp``. ``PURSUIT_OCP_JIT=0`` turns compilation off;
without a C compiler (``$CC``, else ``cc``) it is off too. A cache entry is
named by a key the caller derives from everything the functions depend on,
so a stale binary is never loaded; it is written under a temporary name and
renamed, so concurrent processes never load half a file.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import threading
import time
from pathlib import Path
from typing import Callable, Optional, Sequence

import casadi as ca

__all__ = ["cache_dir", "enabled", "load", "compiled", "FLAGS"]

#: Compiler flags: -O1 is ~3x faster to compile than -O2 for the same speed here.
FLAGS = ("-O1", "-shared", "-fPIC")
#: A build lock older than this (s) is from a process that died: ignore it.
STALE_LOCK_S = 120.0

_lock = threading.Lock()
_building: set[str] = set()


def cache_dir() -> Path:
    """Where compiled functions are kept."""
    if os.environ.get("PURSUIT_OCP_CACHE"):
        return Path(os.environ["PURSUIT_OCP_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "pursuit_ocp"


def _compiler() -> Optional[str]:
    return shutil.which(os.environ.get("CC", "cc"))


def enabled() -> bool:
    """True when functions may be compiled (a compiler exists, not turned off)."""
    return os.environ.get("PURSUIT_OCP_JIT", "1") != "0" and _compiler() is not None


def load(functions: Sequence[ca.Function], key: str) -> Optional[dict]:
    """The compiled twins of ``functions`` if the cache has them, else None.

    A damaged entry is removed (and so rebuilt by the next :func:`compiled`).
    """
    path = cache_dir() / f"{key}.so"
    if not (enabled() and path.exists()):
        return None
    try:
        return {f.name(): ca.external(f.name(), str(path)) for f in functions}
    except RuntimeError:
        path.unlink(missing_ok=True)
        return None


def compiled(functions: Sequence[ca.Function], key: str, *, wait: bool = False,
             on_ready: Optional[Callable[[dict], None]] = None) -> Optional[dict]:
    """The compiled twins of ``functions``, from the cache or compiled now.

    Parameters
    ----------
    functions : sequence of casadi.Function
        Built functions with distinct names.
    key : str
        A file-name-safe digest of everything the functions depend on.
    wait : bool
        Compile in this thread and return the result (True), or in a
        background thread that calls ``on_ready`` with it when done (False).
    on_ready : callable, optional
        ``on_ready({name: Function})``, called from the background thread.

    Returns
    -------
    dict or None
        ``{name: Function}`` when available now; None when compilation is
        off, failed, or is running in the background.
    """
    if not enabled():
        return None
    found = load(functions, key)
    if found is not None:
        return found
    path = cache_dir() / f"{key}.so"
    with _lock:
        if key in _building:
            return None
        _building.add(key)

    def build() -> Optional[dict]:
        try:
            return _build(functions, path)
        finally:
            with _lock:
                _building.discard(key)

    if wait:
        return build()

    def background():
        result = build()
        if result is not None and on_ready is not None:
            on_ready(result)
    threading.Thread(target=background, name=f"jit-{key[:8]}", daemon=True).start()
    return None


def _build(functions, path: Path) -> Optional[dict]:
    path.parent.mkdir(parents=True, exist_ok=True)
    lock = path.with_suffix(".building")
    try:
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        os.close(fd)
    except FileExistsError:           # another process builds it, unless it died doing so
        if time.time() - lock.stat().st_mtime < STALE_LOCK_S:
            return None
        lock.unlink(missing_ok=True)
        return _build(functions, path)
    try:
        with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
            gen = ca.CodeGenerator("pursuit_functions.c", {"with_header": False})
            for f in functions:
                gen.add(f)
            source = Path(tmp) / "functions.c"
            source.write_text(gen.dump())
            binary = Path(tmp) / "functions.so"
            done = subprocess.run([_compiler(), *FLAGS, "-o", str(binary), str(source)],
                                  capture_output=True, timeout=600)
            if done.returncode != 0:
                return None
            os.replace(binary, path)
        return {f.name(): ca.external(f.name(), str(path)) for f in functions}
    except (OSError, subprocess.SubprocessError, RuntimeError):
        return None
    finally:
        lock.unlink(missing_ok=True)
