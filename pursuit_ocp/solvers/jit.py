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
entry at a time (an exclusive ``flock`` that the compiler process holds while
it runs, so a build that dies releases it).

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

try:
    import fcntl
except ImportError:  # not a POSIX system: nothing is compiled
    fcntl = None  # type: ignore[assignment]  # the optional-import idiom: None off POSIX

__all__ = ["cache_dir", "enabled", "load", "compiled", "platform_tag", "FLAGS"]

#: Compiler flags: -O1 is ~3x faster to compile than -O2 for the same speed here.
FLAGS = ("-O1", "-shared", "-fPIC")
#: Longest a compile may take, or be waited for (s).
COMPILE_TIMEOUT_S = 900

_lock = threading.Lock()
_waiting: dict[str, list] = {}  # key -> callbacks of a build in progress here
_done: dict[str, threading.Event] = {}


def cache_dir() -> Path:
    """Where compiled functions are kept."""
    if os.environ.get("PURSUIT_OCP_CACHE"):
        return Path(os.environ["PURSUIT_OCP_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "pursuit_ocp"


def platform_tag() -> str:
    """What a binary depends on besides its source: system, machine, CasADi, flags."""
    version = ca.__version__  # type: ignore[attr-defined]  # CasADi's stubs omit __version__
    return f"{platform.system()}-{platform.machine()}-casadi{version}-{' '.join(FLAGS)}"


def _compiler() -> Optional[str]:
    return shutil.which(os.environ.get("CC", "cc"))


def _allowed() -> bool:
    return os.environ.get("PURSUIT_OCP_JIT", "1") != "0"


def enabled() -> bool:
    """True when functions may be compiled here (a compiler exists, not turned off)."""
    return _allowed() and fcntl is not None and _compiler() is not None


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


def compiled(
    functions: Sequence[ca.Function],
    key: str,
    *,
    wait: bool = False,
    on_ready: Optional[Callable[[dict], None]] = None,
) -> Optional[dict]:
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
        threading.Thread(
            target=_build_and_tell, args=(functions, key), name=f"jit-{key[:12]}", daemon=True
        ).start()
    if not wait:
        return None
    done.wait(COMPILE_TIMEOUT_S)
    return load(functions, key)


def _build_and_tell(functions, key: str) -> None:
    try:
        ok = _build(functions, key)
    except Exception:  # nothing may escape a background thread
        ok = False
    with _lock:
        callbacks = _waiting.pop(key, [])
        _done.pop(key).set()
    result = load(functions, key) if ok else None
    for tell in callbacks if result is not None else ():
        try:
            tell(result)
        except Exception:  # a caller's callback: its failure is its own
            pass


def _build(functions, key: str) -> bool:
    """Generate, compile (detached) and install one entry; True when it is there.

    One build per entry: an exclusive ``flock`` on ``<key>.lock``, handed on to
    the compiler process, so it is held exactly as long as a build runs and is
    released by the system when that process ends, however it ends.
    """
    folder = cache_dir()
    path = folder / f"{key}.so"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(folder / f"{key}.lock", os.O_CREAT | os.O_RDWR, 0o644)
    except OSError:
        return False
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:  # another build of it runs: wait for that one
            return _await(fd, path)
        if path.exists():  # it finished while we looked
            return True
        for leftover in folder.glob(f".{key}.*"):  # of builds that died
            leftover.unlink(missing_ok=True)
        stem = f".{key}.{os.getpid()}"
        gen = ca.CodeGenerator("pursuit_functions.c", {"with_header": False})
        for f in functions:
            gen.add(f)
        source = folder / f"{stem}.c"
        source.write_text(gen.dump())
        binary = folder / f"{stem}.so.tmp"
        compiler = _compiler()
        if compiler is None:  # gone since enabled() looked: no build
            return False
        # The compiler outlives this process if need be (it holds the lock), installs
        # the entry by renaming, then removes its source.
        script = (
            f"{shlex.quote(compiler)} {' '.join(FLAGS)} -o {shlex.quote(str(binary))} "
            f"{shlex.quote(str(source))} && mv -f {shlex.quote(str(binary))} "
            f"{shlex.quote(str(path))}; rm -f {shlex.quote(str(source))} "
            f"{shlex.quote(str(binary))}"
        )
        proc = subprocess.Popen(
            ["sh", "-c", script],
            start_new_session=True,
            pass_fds=(fd,),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        proc.wait(COMPILE_TIMEOUT_S)
        return path.exists()
    except (OSError, RuntimeError, subprocess.SubprocessError):
        return False
    finally:
        os.close(fd)  # our hold ends; a running compiler keeps its own


def _await(fd: int, path: Path) -> bool:
    """Wait (polling) until no build holds the lock on ``fd``; True when the entry is there."""
    deadline = time.time() + COMPILE_TIMEOUT_S
    while time.time() < deadline:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            time.sleep(0.2)
            continue
        fcntl.flock(fd, fcntl.LOCK_UN)
        return path.exists()
    return False
