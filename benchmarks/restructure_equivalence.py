"""Prove that the package restructure did not change what ``pursuit-solve`` computes.

Every shipped scenario (``scenarios/*.yaml``) is solved twice through the CLI,
``python -m pursuit_ocp SCENARIO --json OUT.json`` (with ``--method both`` for the
open-loop ones; closed-loop ones fly the simulated robot, ``robot.kind: udp`` or ``ros`` ones are
skipped since they run on wall time): once by the code of a base commit, checked out
in a temporary ``git worktree``, and once by the current checkout. Both runs use
``PURSUIT_OCP_JIT=0``, ``PYTHONPATH`` set to their own tree only, and a neutral
working directory; each side's interpreter is checked to import ``pursuit_ocp`` from
the intended tree before anything runs.

The two result JSON files must agree exactly: the same keys, the same values, numbers
``==`` (and of the same JSON type). Timing fields are not compared (see
`TIMING_KEYS` and `TIMING_SUFFIX`), nor the ``NN ms`` timings inside the strings of a
``log`` list. Keys only the new side has are accepted only if listed in
`ALLOWED_ADDITIONS`. The exit codes must agree too, and so must what each run prints
(stdout and stderr line by line, with timings such as ``12 ms`` or ``0.52 s`` masked).

Usage
-----
Run from anywhere, with an interpreter that has the package's dependencies::

    python benchmarks/restructure_equivalence.py
    python benchmarks/restructure_equivalence.py --base 273bf42 --jobs 2 --only 'ex3a-*'
    python benchmarks/restructure_equivalence.py --new-commit 273bf42   # old vs old

``--new-commit COMMIT`` (debug) runs the new side from a second worktree of COMMIT
instead of the current checkout; against the base itself it checks that the outputs
are deterministic. Exit status: 0 if every compared scenario is the same, 1 if any
differs, 2 on a usage or set-up error. The JSON files and each run's stdout and
stderr are kept in ``--out DIR`` (by default a new temporary directory).
"""

from __future__ import annotations

import argparse
import contextlib
import fnmatch
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, List, Optional

import yaml

#: Keys present only on the new side that are accepted. An entry matches a key by its
#: name (``"foo"``) or by its path with list indices as ``[*]`` (``"replans[*].foo"``).
ALLOWED_ADDITIONS: set = {
    "pursuit_ocp_version",  # issue 19: each result says what produced it
    # issue 16: each replan's plan in force, whether it was adopted, what was rejected
    # and the predictions it was made from
    "replans[*].plan",
    "replans[*].adopted",
    "replans[*].rejected_plan",
    "replans[*].predicted",
    # issue 17: the scenario's warnings (a margin below r_obs + r_pursuer), always written:
    # an empty list when there are none, as for every shipped scenario
    "warnings",
}

#: Keys whose values are wall-clock timings and so are not compared (their presence is).
TIMING_KEYS = {"solve_time_s", "build_time_s", "wall_time_s", "replan_time_s"}
TIMING_SUFFIX = "_time_s"
#: In the strings of a ``log`` list, timings such as ``12 ms`` are masked before comparing.
LOG_TIMING = re.compile(r"\d+(\.\d+)? ms")

DEFAULT_BASE = "273bf42"
REPO = Path(__file__).resolve().parent.parent
RUN_TIMEOUT_S = 1800
SHOWN_DIFFERENCES = 5


class SetupError(Exception):
    """The comparison cannot be made (bad commit, code that does not import, ...)."""


@dataclass(frozen=True)
class Run:
    """One CLI run: which code, which scenario file, where the outputs go."""

    side: str  # "old" or "new"
    code_root: str  # the tree on PYTHONPATH
    scenario: str  # absolute path of the scenario YAML
    json_out: str
    cwd: str
    args: tuple


@dataclass
class RunResult:
    run: Run
    exit_code: object  # int, or "timeout"
    seconds: float


@dataclass
class Verdict:
    name: str
    differences: List[str] = field(default_factory=list)
    additions: List[str] = field(default_factory=list)
    notes: List[str] = field(default_factory=list)
    skipped: Optional[str] = None


# --------------------------------------------------------------------------- set-up


def git(*args: str, cwd: Path = REPO) -> str:
    """Run git in ``cwd`` and return its stdout (raises on failure)."""
    done = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise SetupError(f"git {' '.join(args)} failed: {done.stderr.strip()}")
    return done.stdout.strip()


@contextlib.contextmanager
def worktree(commit: str, parent: Path, label: str) -> Iterator[Path]:
    """A detached worktree of ``commit`` under ``parent``, removed however the block ends."""
    path = parent / label
    git("worktree", "add", "--detach", str(path), commit)
    try:
        yield path
    finally:
        subprocess.run(
            ["git", "worktree", "remove", "--force", str(path)], cwd=REPO, capture_output=True
        )
        subprocess.run(["git", "worktree", "prune"], cwd=REPO, capture_output=True)


def run_env(code_root: str) -> dict:
    """The environment of a run: only ``code_root`` on PYTHONPATH, no JIT, no bytecode."""
    env = dict(os.environ)
    env.update(
        PYTHONPATH=code_root,
        PURSUIT_OCP_JIT="0",
        PYTHONDONTWRITEBYTECODE="1",
        MPLBACKEND="Agg",
        OMP_NUM_THREADS="1",
        OPENBLAS_NUM_THREADS="1",
        MKL_NUM_THREADS="1",
    )
    return env


def check_import(code_root: Path, cwd: Path) -> None:
    """Abort unless ``pursuit_ocp`` imports from ``code_root`` under that side's env."""
    done = subprocess.run(
        [sys.executable, "-c", "import pursuit_ocp; print(pursuit_ocp.__file__)"],
        cwd=cwd,
        env=run_env(str(code_root)),
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        tail = "\n  ".join(done.stderr.strip().splitlines()[-5:])
        raise SetupError(
            f"`import pursuit_ocp` fails with PYTHONPATH={code_root}:"
            f"\n  {tail}\n(restructure in progress? try --new-commit COMMIT)"
        )
    found = Path(done.stdout.strip()).resolve()
    if not found.is_relative_to(code_root.resolve() / "pursuit_ocp"):
        raise SetupError(
            f"with PYTHONPATH={code_root}, {sys.executable} imports "
            f"pursuit_ocp from {found}, not from that tree (an installed copy "
            "ahead of PYTHONPATH?); uninstall it or use another interpreter"
        )
    print(f"  {code_root}: pursuit_ocp from {found}")


# --------------------------------------------------------------------------- running


def read_scenario(path: Path) -> dict:
    """The scenario YAML as a dict ({} if it does not parse as one)."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError):
        return {}
    return data if isinstance(data, dict) else {}


def _section(data: dict, key: str) -> dict:
    value = data.get(key)
    return value if isinstance(value, dict) else {}


def is_closed_loop(data: dict) -> bool:
    return _section(data, "controller").get("mode") == "shrinking"


def is_external(data: dict) -> bool:
    """A scenario flown against an external robot (UDP, ROS 2): on wall time, not compared."""
    return _section(data, "robot").get("kind") in ("udp", "ros")


def cli_args(data: dict) -> tuple:
    """Extra CLI arguments: open-loop scenarios are cross-checked with ``--method both``."""
    return () if is_closed_loop(data) else ("--method", "both")


def execute(run: Run) -> RunResult:
    """Run the CLI once (in a pool worker); stdout/stderr go beside the JSON."""
    out = Path(run.json_out)
    with open(out.with_suffix(".stdout"), "w") as so, open(out.with_suffix(".stderr"), "w") as se:
        start = time.perf_counter()
        try:
            code = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "pursuit_ocp",
                    run.scenario,
                    "--json",
                    run.json_out,
                    *run.args,
                ],
                cwd=run.cwd,
                env=run_env(run.code_root),
                stdout=so,
                stderr=se,
                timeout=RUN_TIMEOUT_S,
            ).returncode
        except subprocess.TimeoutExpired:
            code = "timeout"
    return RunResult(run, code, time.perf_counter() - start)


def run_all(runs: List[Run], jobs: int) -> dict:
    """Run every job on a pool of ``jobs`` processes; results keyed by (side, scenario)."""
    results = {}
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for future in as_completed([pool.submit(execute, run) for run in runs]):
            res = future.result()
            name = Path(res.run.json_out).stem
            print(
                f"  ran {res.run.side} {name}: exit {res.exit_code}, {res.seconds:.1f} s",
                flush=True,
            )
            results[(res.run.side, name)] = res
    return results


# --------------------------------------------------------------------------- comparing


def is_timing_key(key: str) -> bool:
    return key in TIMING_KEYS or key.endswith(TIMING_SUFFIX)


def pattern_of(path: str) -> str:
    """A key path with its list indices as ``[*]``."""
    return re.sub(r"\[\d+\]", "[*]", path)


def show(value) -> str:
    text = json.dumps(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def same_scalar(old, new) -> bool:
    """Exact equality, of the same JSON type (bool, int, float, str, null); NaN == NaN."""
    if type(old) is not type(new):
        return False
    if isinstance(old, float) and math.isnan(old) and math.isnan(new):
        return True
    return old == new


def compare(old, new, path: str, verdict: Verdict, in_log: bool = False) -> None:
    """Walk both values together, recording each difference in ``verdict``."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in old:
            sub = f"{path}.{key}" if path else key
            if key not in new:
                verdict.differences.append(f"{sub}: old={show(old[key])} new=<missing>")
            elif not is_timing_key(key):
                compare(old[key], new[key], sub, verdict, in_log=(key == "log"))
        for key in new:
            if key not in old:
                sub = f"{path}.{key}" if path else key
                verdict.additions.append(sub)
                if key not in ALLOWED_ADDITIONS and pattern_of(sub) not in ALLOWED_ADDITIONS:
                    verdict.differences.append(f"{sub}: old=<missing> new={show(new[key])}")
    elif isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            verdict.differences.append(f"{path}: old has {len(old)} items, new {len(new)}")
        for i, (a, b) in enumerate(zip(old, new)):
            if in_log and isinstance(a, str) and isinstance(b, str):
                a, b = LOG_TIMING.sub("<ms>", a), LOG_TIMING.sub("<ms>", b)
            compare(a, b, f"{path}[{i}]", verdict)
    elif not same_scalar(old, new):
        verdict.differences.append(f"{path}: old={show(old)} new={show(new)}")


TIMING_TEXT = re.compile(r"\d+(\.\d+)? m?s\b")


def load_json(path: Path):
    """The parsed JSON file, or None if the run wrote none (raises on a broken one)."""
    return json.loads(path.read_text()) if path.exists() else None


def judge(old: RunResult, new: RunResult, verdict: Verdict) -> Verdict:
    """Compare exit codes, JSON files and printed output (timings masked) of two runs."""
    if old.exit_code != new.exit_code:
        verdict.differences.append(f"exit code: old={old.exit_code} new={new.exit_code}")
    try:
        a, b = load_json(Path(old.run.json_out)), load_json(Path(new.run.json_out))
    except ValueError as exc:
        verdict.differences.append(f"unreadable JSON: {exc}")
        return verdict
    if a is None and b is None:
        verdict.notes.append(f"no JSON on either side (exit {old.exit_code})")
    elif a is None or b is None:
        verdict.differences.append(f"JSON written: old={a is not None} new={b is not None}")
    else:
        compare(a, b, "", verdict)
    for stream in (".stdout", ".stderr"):
        texts = [masked_output(Path(r.run.json_out).with_suffix(stream)) for r in (old, new)]
        if texts[0] != texts[1]:
            line = next(
                i for i, (x, y) in enumerate(zip(texts[0] + [""], texts[1] + [""])) if x != y
            )
            verdict.differences.append(
                f"{stream[1:]} line {line + 1}: "
                f"old={(texts[0] + [''])[line]!r} "
                f"new={(texts[1] + [''])[line]!r}"
            )
    return verdict


def masked_output(path: Path) -> List[str]:
    """A run's printed lines with the timings (``12.3 ms``, ``0.52 s``) masked."""
    text = path.read_text() if path.exists() else ""
    return [TIMING_TEXT.sub("<time>", line) for line in text.splitlines()]


# --------------------------------------------------------------------------- driving


def plan_runs(names: List[str], old_root: Path, new_root: Path, out: Path, cwd: Path):
    """The runs to make and the verdicts to fill, one per scenario file name."""
    runs, verdicts = [], {}
    for name in names:
        stem = Path(name).stem
        verdict = verdicts[stem] = Verdict(name)
        old_file, new_file = old_root / "scenarios" / name, new_root / "scenarios" / name
        new_data = read_scenario(new_file)
        if is_external(new_data):
            verdict.skipped = "an external robot (runs on wall time)"
            continue
        if not old_file.exists():  # a scenario added since: nothing to compare to
            verdict.skipped = "new since the base commit"
            continue
        old_data = read_scenario(old_file)
        if is_external(old_data):
            verdict.skipped = "an external robot (runs on wall time)"
            continue
        if old_file.read_bytes() != new_file.read_bytes():
            verdict.notes.append("scenario file differs from the base's copy")
        for side, root, file, data in (
            ("old", old_root, old_file, old_data),
            ("new", new_root, new_file, new_data),
        ):
            runs.append(
                Run(
                    side,
                    str(root),
                    str(file),
                    str(out / side / f"{stem}.json"),
                    str(cwd),
                    cli_args(data),
                )
            )
    return runs, verdicts


def report(verdicts: dict, base_hash: str, new_label: str) -> int:
    """Print one line per scenario and the summary; return the exit status."""
    width = max((len(v.name) for v in verdicts.values()), default=0)
    counts = {"same": 0, "different": 0, "skipped": 0}
    additions = set()
    print()
    for v in verdicts.values():
        additions.update(pattern_of(a) for a in v.additions)
        notes = "".join(f" ({n})" for n in v.notes)
        if v.skipped:
            counts["skipped"] += 1
            print(f"{v.name:<{width}}  skipped: {v.skipped}")
        elif v.differences:
            counts["different"] += 1
            more = len(v.differences) - SHOWN_DIFFERENCES
            shown = "; ".join(v.differences[:SHOWN_DIFFERENCES])
            print(
                f"{v.name:<{width}}  DIFFERENT: {shown}"
                + (f"; ... and {more} more" if more > 0 else "")
                + notes
            )
        else:
            counts["same"] += 1
            print(f"{v.name:<{width}}  same{notes}")
    if additions:
        print("\nKeys only the new side has (accept them by adding to ALLOWED_ADDITIONS):")
        for key in sorted(additions):
            allowed = key in ALLOWED_ADDITIONS or key.rsplit(".", 1)[-1] in ALLOWED_ADDITIONS
            print(f"  {key}{'  (allowed)' if allowed else ''}")
    print(
        f"\n{counts['same']} same, {counts['different']} different, "
        f"{counts['skipped']} skipped; base {base_hash}, new {new_label}"
    )
    return 1 if counts["different"] else 0


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument(
        "--base",
        default=DEFAULT_BASE,
        metavar="COMMIT",
        help=f"the commit before the restructure (default {DEFAULT_BASE})",
    )
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="keep the JSON files and run logs here (default: a new temp dir)",
    )
    p.add_argument("--jobs", type=int, default=2, metavar="N", help="CLI runs at once (default 2)")
    p.add_argument(
        "--only",
        metavar="GLOB",
        help="only the scenario files whose name (or stem) matches, e.g. 'ex3a-*'",
    )
    p.add_argument(
        "--new-commit",
        metavar="COMMIT",
        help="debug: run the new side from a worktree of COMMIT instead of the "
        "current checkout (with the base commit: a determinism check)",
    )
    args = p.parse_args(argv)
    if args.jobs < 1:
        p.error("--jobs must be >= 1")
    return args


def select(root: Path, only: Optional[str]) -> List[str]:
    names = sorted(f.name for f in (root / "scenarios").glob("*.yaml"))
    if only:
        names = [
            n for n in names if fnmatch.fnmatch(n, only) or fnmatch.fnmatch(Path(n).stem, only)
        ]
    return names


def compare_trees(args, old_root: Path, new_root: Path, scratch: Path) -> dict:
    """Check both imports, run every selected scenario on both sides and judge them."""
    cwd = scratch / "cwd"
    cwd.mkdir()
    print("imports:")
    check_import(old_root, cwd)
    check_import(new_root, cwd)
    names = select(new_root, args.only)
    if not names:
        raise SetupError(f"no scenario matches --only {args.only!r}")
    out = (args.out or Path(tempfile.mkdtemp(prefix="restructure-eq-out-"))).resolve()
    for side in ("old", "new"):
        (out / side).mkdir(parents=True, exist_ok=True)
    print(f"outputs: {out}")
    runs, verdicts = plan_runs(names, old_root, new_root, out, cwd)
    print(f"running {len(runs)} CLI runs, {args.jobs} at a time:")
    results = run_all(runs, args.jobs)
    for stem, verdict in verdicts.items():
        if ("old", stem) in results:
            judge(results[("old", stem)], results[("new", stem)], verdict)
    return verdicts


def main(argv=None) -> int:
    args = parse_args(argv)
    # SIGTERM as an exception, so that the worktrees are removed then too.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    try:
        return compare_commits(args)
    except SetupError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def compare_commits(args) -> int:
    """Set up the worktrees, compare, report; every worktree is removed on the way out."""
    base_hash = git("rev-parse", "--verify", f"{args.base}^{{commit}}")
    start = time.perf_counter()
    with contextlib.ExitStack() as stack:
        scratch = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="restructure-eq-")))
        old_root = stack.enter_context(worktree(base_hash, scratch, "old"))
        if args.new_commit:
            new_hash = git("rev-parse", "--verify", f"{args.new_commit}^{{commit}}")
            new_root, new_label = (
                stack.enter_context(worktree(new_hash, scratch, "new")),
                f"{new_hash} (worktree)",
            )
        else:
            new_root, new_label = REPO, f"current checkout {REPO}"
        verdicts = compare_trees(args, old_root, new_root, scratch)
    status = report(verdicts, base_hash, new_label)
    print(f"took {time.perf_counter() - start:.0f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())
