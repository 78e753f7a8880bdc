"""Which animation files can be written here, decided before a run starts.

Kept free of matplotlib so that `cotransport run --animate FILE` can refuse an unusable
target at once, instead of after a long simulation.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

#: Extensions `write_animation` knows, and what writes them.
FORMATS = {".gif": "pillow", ".mp4": "ffmpeg"}

FFMPEG_HINT = 'pip install "cotransport[video]" (it bundles one) or put ffmpeg on PATH'


class AnimationTargetError(ValueError):
    """An animation file that cannot be written: unknown extension or no encoder."""


def find_ffmpeg() -> str | None:
    """An ffmpeg executable: from PATH, else the one bundled by `imageio-ffmpeg`, else None."""
    exe = shutil.which("ffmpeg")
    if exe:
        return exe
    try:
        import imageio_ffmpeg  # the optional "video" extra
    except ImportError:
        return None
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError:  # the package is there but its binary is not
        return None


def check_animation_target(path: str | os.PathLike[str]) -> Path:
    """Return `path` as a Path if an animation can be written there, else raise
    `AnimationTargetError` with a one-line message saying what to do."""
    path = Path(path)
    suffix = path.suffix.lower()
    # The messages leave out the path: callers (the CLI) put it in front themselves.
    known = " or ".join(FORMATS)
    if path.is_dir():
        raise AnimationTargetError(f"is a directory: give a file name ending in {known}")
    if not suffix:
        raise AnimationTargetError(f"no file extension: use {known}")
    if suffix not in FORMATS:
        raise AnimationTargetError(f"unknown animation format '{path.suffix}': use {known}")
    if FORMATS[suffix] == "ffmpeg" and find_ffmpeg() is None:
        raise AnimationTargetError(f"an .mp4 needs ffmpeg and none was found: {FFMPEG_HINT}; "
                                   "or write a .gif")
    return path
