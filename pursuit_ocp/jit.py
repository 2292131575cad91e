"""Compiled CasADi functions, cached on disk across runs.

CasADi evaluates a Function in its virtual machine (about 7 ns per
instruction here); the same Function generated as C and compiled runs about
ten times faster. Compiling takes seconds, so it is done once per machine:
:func:`compiled` returns the functions from the cache when they are there,
and otherwise (``wait=False``) has them compiled in the background while the
caller goes on with the virtual machine.

The C source is generated in a thread of this process; the compiler runs as
a detached process that renames its output into the cache itself, so a short
run that exits first still leaves the entry for the next one. Entries are
written under a temporary name and renamed (never written in place: a
loaded library must not change under the process using it), one build per
entry at a time (a lock file naming the owner's pid; a lock whose owner is
gone, or older than :data:`STALE_LOCK_S`, is from a build that died).

The cache is ``$PURSUIT_OCP_CACHE``, else ``$XDG_CACHE_HOME/pursuit_ocp``,
else ``~/.cache/pursuit_ocp``. ``PURSUIT_OCP_JIT=0`` turns compiled functions
off; without a C compiler (``$CC``, else ``cc``) nothing is compiled, but
cached entries are still loaded.
"""
from __future__ import annotations

import os
import platform
import shlex
import shutil
import subprocess
import threading
import time
from pathlib import Path
from typing import Callable, Optional, Sequence

import casadi as ca

__all__ = ["cache_dir", "enabled", "load", "compiled", "platform_tag", "FLAGS"]

#: Compiler flags: -O1 is ~3x faster to compile than -O2 for the same speed here.
FLAGS = ("-O1", "-shared", "-fPIC")
#: Longest a compile may take (s) ...
COMPILE_TIMEOUT_S = 900
#: ... and the age (s) past which a build lock is taken to be from a dead build.
STALE_LOCK_S = COMPILE_TIMEOUT_S + 60

_lock = threading.Lock()
_waiting: dict[str, list] = {}      # key -> callbacks of a build in progress here
_done: dict[str, threading.Event] = {}


def cache_dir() -> Path:
    """Where compiled functions are kept."""
    if os.environ.get("PURSUIT_OCP_CACHE"):
        return Path(os.environ["PURSUIT_OCP_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "pursuit_ocp"


def platform_tag() -> str:
    """What a binary depends on besides its source: system, machine, CasADi, flags."""
    return f"{platform.system()}-{platform.machine()}-casadi{ca.__version__}-{' '.join(FLAGS)}"


def _compiler() -> Optional[str]:
    return shutil.which(os.environ.get("CC", "cc"))


def _allowed() -> bool:
    return os.environ.get("PURSUIT_OCP_JIT", "1") != "0"


def enabled() -> bool:
    """True when functions may be compiled here (a compiler exists, not turned off)."""
    return _allowed() and _compiler() is not None


def load(functions: Sequence[ca.Function], key: str) -> Optional[dict]:
    """The compiled twins ``{name: Function}`` of ``functions`` if cached, else None.

    A damaged entry is removed (and so rebuilt by the next :func:`compiled`).
    """
    path = cache_dir() / f"{key}.so"
    if not (_allowed() and path.exists()):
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
        A file-name-safe digest of everything the functions depend on
        (include :func:`platform_tag`).
    wait : bool
        Block until they are compiled (also when another caller of this
        process started the build) and return them (True); or return at once
        and call ``on_ready`` from a background thread when they are (False).
    on_ready : callable, optional
        ``on_ready({name: Function})``.

    Returns
    -------
    dict or None
        ``{name: Function}`` when available now; None when compilation is
        off, failed, or goes on in the background.
    """
    found = load(functions, key)
    if found is not None or not enabled():
        return found
    with _lock:
        starting = key not in _waiting
        if starting:
            _waiting[key], _done[key] = [], threading.Event()
        if on_ready is not None:
            _waiting[key].append(on_ready)
        done = _done[key]
    if starting:
        threading.Thread(target=_build_and_tell, args=(functions, key), name=f"jit-{key[:12]}",
                         daemon=True).start()
    if not wait:
        return None
    done.wait(COMPILE_TIMEOUT_S)
    return load(functions, key)


def _build_and_tell(functions, key: str) -> None:
    try:
        ok = _build(functions, key)
    except Exception:                   # nothing may escape a background thread
        ok = False
    with _lock:
        callbacks = _waiting.pop(key, [])
        _done.pop(key).set()
    result = load(functions, key) if ok else None
    if result is not None:
        for tell in callbacks:
            tell(result)


def _build(functions, key: str) -> bool:
    """Generate, compile (detached) and install one entry; True when it is there."""
    folder = cache_dir()
    path = folder / f"{key}.so"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        lock = folder / f"{key}.building"
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            os.write(fd, str(os.getpid()).encode())
            os.close(fd)
        except FileExistsError:         # another process builds it, unless that build died
            if _alive(lock):
                return _await(path)
            lock.unlink(missing_ok=True)
            return _build(functions, key)
        for leftover in folder.glob(f".{key}.*"):   # of builds that died (we hold the lock)
            leftover.unlink(missing_ok=True)
        stem = f".{key}.{os.getpid()}"
        gen = ca.CodeGenerator("pursuit_functions.c", {"with_header": False})
        for f in functions:
            gen.add(f)
        source = folder / f"{stem}.c"
        source.write_text(gen.dump())
        binary = folder / f"{stem}.so.tmp"
        # The compiler outlives this process if need be: it installs the entry
        # (rename), then removes its source and the lock.
        script = (f"{shlex.quote(_compiler())} {' '.join(FLAGS)} -o {shlex.quote(str(binary))} "
                  f"{shlex.quote(str(source))} && mv -f {shlex.quote(str(binary))} "
                  f"{shlex.quote(str(path))}; rm -f {shlex.quote(str(source))} "
                  f"{shlex.quote(str(binary))} {shlex.quote(str(lock))}")
        proc = subprocess.Popen(["sh", "-c", script], start_new_session=True,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        lock.write_text(str(proc.pid))  # the build's owner from now on
        proc.wait(COMPILE_TIMEOUT_S)
        return path.exists()
    except (OSError, subprocess.SubprocessError):
        return False


def _alive(lock: Path) -> bool:
    """Whether the build holding ``lock`` (its owner's pid inside) may still finish."""
    try:
        if time.time() - lock.stat().st_mtime > STALE_LOCK_S:
            return False
        pid = int(lock.read_text() or 0)
    except (OSError, ValueError):       # gone (finished) or being written: wait for it
        return lock.exists()
    if pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:             # alive, someone else's
        return True
    return True


def _await(path: Path) -> bool:
    """Wait for another process's build of ``path``."""
    lock = path.with_suffix(".building")
    deadline = time.time() + COMPILE_TIMEOUT_S
    while lock.exists() and _alive(lock) and time.time() < deadline:
        time.sleep(0.2)
    return path.exists()
