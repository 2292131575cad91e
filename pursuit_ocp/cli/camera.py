"""``pursuit-camera``: print markers and calibrate the overhead camera; the camera sources of
``pursuit-solve --frames`` / ``--camera``.

Subcommands::

    pursuit-camera markers --dictionary DICT_4X4_50 --ids 0-3 --out DIR [--pixels 600]
    pursuit-camera calibrate IMAGE --points PAIRS.csv [--out CAMERA.yaml]

``calibrate`` fits the homography image (u, v) -> plane (x, y) to the pairs of
``PAIRS.csv`` (columns u, v, x, y; at least 4 rows, no 3 points on a line),
writes the scenario's ``camera.homography`` block (to ``--out`` or stdout) and
prints the reprojection error in px and in m. Bad input is one line, exit 2.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..camera.frames import open_frames
from ..camera.markers import marker_image, opencv, read_image
from ..camera.source import FrameSource, LiveSource
from ..errors import CameraError
from ..scenario.camera import ARUCO_DICTIONARIES, ARUCO_SIZES
from ..scenario.homography import DegenerateCalibration, apply_homography, homography_from_pairs
from .common import OneLineParser, fail

__all__ = ["main", "entry_point", "camera_source"]

PROG = "pursuit-camera"


def _parser():
    p = OneLineParser(
        prog=PROG,
        description="ArUco markers for the overhead camera: print "
        "them, and calibrate the camera's homography to the motion plane "
        "(see docs/camera.md).",
    )
    sub = p.add_subparsers(dest="command", metavar="{markers,calibrate}")
    sub.required = True
    m = sub.add_parser("markers", help="write printable marker images (PNG)")
    m.add_argument(
        "--dictionary",
        default="DICT_4X4_50",
        choices=ARUCO_DICTIONARIES,
        metavar="NAME",
        help="ArUco dictionary (default: DICT_4X4_50)",
    )
    m.add_argument(
        "--ids",
        default="0-3",
        metavar="IDS",
        help="marker ids: a list and ranges, e.g. 0,1,5-7 (default: 0-3)",
    )
    m.add_argument("--out", required=True, metavar="DIR", help="folder for marker-ID.png")
    m.add_argument(
        "--pixels",
        type=int,
        default=600,
        metavar="N",
        help="side of each marker, px, without its white margin (default: 600)",
    )
    c = sub.add_parser("calibrate", help="fit the image -> plane homography to point pairs")
    c.add_argument("image", metavar="IMAGE", help="a frame of the camera (to check the pixels)")
    c.add_argument(
        "--points",
        required=True,
        metavar="PAIRS.csv",
        help="columns u, v (px) and x, y (m); at least 4 rows",
    )
    c.add_argument(
        "--out",
        metavar="CAMERA.yaml",
        help="write the camera.homography block here (default: print it)",
    )
    for sp in (m, c):
        sp.error = p.error
    # the top-level --help lists every subcommand's options (from their own usage lines)
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "subcommands (each has --help):\n" + "\n".join(
        "  " + " ".join(sp.format_usage().split()[1:]) for sp in (m, c)
    )
    return p


def _ids(text: str, size: int) -> list[int]:
    ids: list[int] = []
    for part in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise ValueError(f"--ids: expected ids and ranges like 0,1,5-7, got {text!r}")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi < lo or hi >= size:
            raise ValueError(f"--ids: expected ids from 0 to {size - 1}, got {part.strip()!r}")
        ids += range(lo, hi + 1)
    return sorted(set(ids))


def _markers(args) -> int:
    try:
        ids = _ids(args.ids, ARUCO_SIZES[args.dictionary])
        if not 16 <= args.pixels <= 10000:
            raise ValueError(f"--pixels: expected 16 to 10000, got {args.pixels}")
        cv2 = opencv()
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        for mid in ids:
            path = out / f"marker-{mid}.png"
            if not cv2.imwrite(str(path), marker_image(args.dictionary, mid, args.pixels)):
                raise OSError(f"cannot write {path}")
    except (ValueError, CameraError, OSError) as exc:
        return fail(PROG, str(exc))
    print(
        f"{len(ids)} markers of {args.dictionary} in {out}: marker-ID.png, {args.pixels} px "
        "each plus a white margin; print them all at one size and measure the black square's "
        "side for camera.marker_size"
    )
    return 0


def read_pairs(path) -> np.ndarray:
    """``PAIRS.csv`` (header u,v,x,y) as an (n, 4) array; ValueError (one line) if bad."""
    try:
        rows = list(csv.reader(Path(path).read_text().splitlines()))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path}: cannot read it: {exc}") from None
    rows = [r for r in rows if "".join(r).strip()]
    if not rows or [c.strip().lower() for c in rows[0]] != ["u", "v", "x", "y"]:
        raise ValueError(f"{path}: expected the header line u,v,x,y")
    out = []
    for no, row in enumerate(rows[1:], 2):
        try:
            vals = [float(c) for c in row]
        except ValueError:
            vals = []
        if len(vals) != 4 or not np.all(np.isfinite(vals)):
            raise ValueError(
                f"{path}:{no}: expected 4 finite numbers u,v,x,y, got {','.join(row)!r}"
            )
        out.append(vals)
    return np.array(out).reshape(-1, 4)


def _calibrate(args) -> int:
    try:
        pairs = read_pairs(args.points)
        h = homography_from_pairs(pairs[:, :2], pairs[:, 2:])
        image = read_image(args.image)
    except (ValueError, CameraError) as exc:  # DegenerateCalibration is a ValueError
        kind = "degenerate calibration: " if isinstance(exc, DegenerateCalibration) else ""
        return fail(PROG, f"{args.points}: {kind}{exc}" if kind else str(exc))
    if image is None:
        return fail(PROG, f"{args.image}: cannot read it as an image")
    height, width = image.shape[:2]
    uv = pairs[:, :2]
    outside = int(
        np.sum((uv[:, 0] < 0) | (uv[:, 1] < 0) | (uv[:, 0] > width - 1) | (uv[:, 1] > height - 1))
    )
    if outside:
        return fail(
            PROG,
            f"{args.points}: {outside} of the (u, v) points lie outside the "
            f"{width} x {height} px image",
        )
    err_m = np.hypot(*(apply_homography(h, uv) - pairs[:, 2:]).T)
    err_px = np.hypot(*(apply_homography(np.linalg.inv(h), pairs[:, 2:]) - uv).T)
    block = "camera:\n  homography:\n" + "".join(
        "    - [" + ", ".join(f"{v:.12g}" for v in row) + "]\n" for row in h
    )
    try:
        if args.out:
            Path(args.out).write_text(block)
    except OSError as exc:
        return fail(PROG, f"cannot write {args.out}: {exc}")
    if not args.out:
        print(block, end="")
    print(
        f"reprojection error over {len(pairs)} pairs: RMS {np.sqrt(np.mean(err_px**2)):.3g}"
        f" px (max {err_px.max():.3g} px), RMS {np.sqrt(np.mean(err_m**2)):.3g} m "
        f"(max {err_m.max():.3g} m)" + (f"; wrote {args.out}" if args.out else ""),
        file=sys.stderr if not args.out else sys.stdout,
    )
    return 0


def camera_source(scenario, frames: Optional[str], fps: Optional[float], device: Optional[str]):
    """The measurement source of ``pursuit-solve --frames`` / ``--camera``, or an error line.

    Returns
    -------
    (source or None, str or None)
        The source, or the one-line reason it cannot be made.
    """
    if scenario.camera is None:
        return None, (
            f"{scenario.source}: --frames/--camera need the scenario's camera section "
            "(dictionary, markers, homography); see docs/camera.md"
        )
    try:
        if frames is not None:
            source = FrameSource(scenario, open_frames(frames, fps))
            misses = source.first_frame_misses()
            if misses:
                return None, (
                    f"{frames}: the first frame does not show {', '.join(misses)}: "
                    "the closed loop starts from every object's first measurement"
                )
            return source, None
        assert device is not None  # the caller gives frames or device
        index = int(device) if re.fullmatch(r"\d+", device) else device
        return LiveSource(scenario, index), None
    except CameraError as exc:
        return None, str(exc)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run ``pursuit-camera``; returns the exit code."""
    args = _parser().parse_args(argv)
    return _markers(args) if args.command == "markers" else _calibrate(args)


def entry_point() -> None:
    """Console-script entry: ``sys.exit(main())``."""
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
