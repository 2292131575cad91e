"""Recorded frames with their mission times: a folder of images, or a video file.

:func:`open_frames` accepts

* a folder of images named by their mission time in milliseconds
  (``004800.png`` is t = 4.8 s; ``.png``, ``.jpg``, ``.jpeg``, ``.bmp``,
  ``.tif``, ``.tiff``; other files are ignored);
* a folder with a ``frames.csv`` of ``file,t`` rows (a header line, ``t`` in
  seconds from the mission start, files relative to the folder);
* a video file: frame k at ``t = k / fps`` (``fps``: given, or the file's own rate).

and returns a :class:`Frames`, read once in time order: ``peek_time()`` and
``next() -> (t, label, image)``, the image None when the frame cannot be read
(the caller skips and counts it). Problems with the folder or file as a whole
are a :class:`~pursuit_ocp.errors.CameraError` (one line).
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path
from typing import Optional, Union


from ..errors import CameraError
from .markers import opencv, read_image

__all__ = ["Frames", "open_frames", "IMAGE_SUFFIXES"]

#: The image files a frame folder may hold.
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


class Frames:
    """A time-ordered sequence of frames, read once, in order.

    Parameters
    ----------
    next_frame : callable
        ``next_frame() -> (t, label, image or None)``, or None at the end.
    source : str
        The folder or video, for messages.
    closer : callable, optional
        Releases the file.
    """

    def __init__(self, next_frame, source: str, closer=None):
        self._next, self.source, self._closer = next_frame, source, closer
        self._ahead = self._next()

    def peek_time(self) -> Optional[float]:
        """Mission time of the next frame, s (None when there is none)."""
        return None if self._ahead is None else self._ahead[0]

    def next(self) -> Optional[tuple]:
        """``(t, label, image)`` of the next frame (image None if unreadable), or None."""
        frame, self._ahead = self._ahead, (self._next() if self._ahead is not None else None)
        return frame

    def close(self) -> None:
        """Release a video file."""
        if self._closer is not None:
            self._closer()
            self._closer = None


def _folder(folder: Path) -> Frames:
    listing = folder / "frames.csv"
    if listing.is_file():
        items = _read_listing(listing)
    else:
        items = []
        for f in folder.iterdir():
            if f.suffix.lower() in IMAGE_SUFFIXES and re.fullmatch(r"\d+", f.stem):
                items.append((int(f.stem) / 1000.0, f.name))
    if not items:
        raise CameraError(
            f"{folder}: no frames: expected images named by their mission time "
            "in ms (004800.png is t = 4.8 s) or a frames.csv of file,t"
        )
    items.sort()
    for (t0, a), (t1, b) in zip(items, items[1:]):
        if t1 <= t0:
            raise CameraError(f"{folder}: frames {a} and {b} have the same time t = {t0:g} s")
    pending = iter(items)

    def next_frame():
        item = next(pending, None)
        return None if item is None else (item[0], item[1], read_image(folder / item[1]))

    return Frames(next_frame, str(folder))


def _read_listing(listing: Path) -> list:
    try:
        rows = list(csv.reader(listing.read_text().splitlines()))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise CameraError(f"{listing}: cannot read it: {exc}") from None
    if not rows or [c.strip().lower() for c in rows[0]] != ["file", "t"]:
        raise CameraError(f"{listing}: expected the header line 'file,t'")
    items = []
    for no, row in enumerate(rows[1:], 2):
        if not row or not "".join(row).strip():
            continue
        try:
            name, t = row[0].strip(), float(row[1])
        except (IndexError, ValueError):
            raise CameraError(
                f"{listing}:{no}: expected file,t (t a number of seconds), got {','.join(row)!r}"
            ) from None
        if not (math.isfinite(t) and t >= 0) or not name:
            raise CameraError(
                f"{listing}:{no}: expected a file name and a time t >= 0 s, got {','.join(row)!r}"
            )
        items.append((t, name))
    return items


def _video(path: Path, fps: Optional[float]) -> Frames:
    cv2 = opencv()
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise CameraError(f"{path}: cannot open it as a video")
    rate = float(fps) if fps is not None else float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
    if not (math.isfinite(rate) and rate > 0):
        cap.release()
        raise CameraError(f"{path}: the video does not say its frame rate; give --fps")
    count = [0]

    def next_frame():
        ok, image = cap.read()
        if not ok:
            return None
        k, count[0] = count[0], count[0] + 1
        return k / rate, f"frame {k}", image

    frames = Frames(next_frame, str(path), cap.release)
    if frames.peek_time() is None:
        frames.close()
        raise CameraError(f"{path}: no frame could be read from the video")
    return frames


def open_frames(path: Union[str, Path], fps: Optional[float] = None) -> Frames:
    """The frames of a folder or a video file (see the module docstring).

    Parameters
    ----------
    path : str or Path
    fps : float, optional
        Video only: frames per second (default: the file's own rate).

    Raises
    ------
    CameraError
        Missing path, no frames, a bad ``frames.csv``, ``fps`` given for a folder,
        a video that cannot be opened.
    """
    path = Path(path)
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        raise CameraError(f"--fps: expected a number > 0, got {fps:g}")
    if path.is_dir():
        if fps is not None:
            raise CameraError(
                f"{path}: --fps is for a video file; a folder's frames are "
                "timed by their names or frames.csv"
            )
        return _folder(path)
    if not path.exists():
        raise CameraError(f"{path}: no such folder or video file")
    return _video(path, fps)
