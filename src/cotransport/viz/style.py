"""Colours and labels shared by every figure (no matplotlib import here).

The three tasks of the paper keep fixed colours in every picture; plugin tasks take the
next colour of a fallback palette in the order the trace names them, so one run's
pictures agree with each other.
"""

from __future__ import annotations

from collections.abc import Iterable

#: The built-in tasks (colour-blind-safe hues from Okabe & Ito).
TASK_COLOURS: dict[str, str] = {
    "search": "#0072B2",  # blue: sensing
    "displace": "#D55E00",  # vermilion: sensing + acting
    "handle": "#009E73",  # green: acting
}
#: For plugin tasks, in order.
FALLBACK_COLOURS = ("#CC79A7", "#E69F00", "#56B4E9", "#8C564B", "#7F7F7F", "#BCBD22", "#17BECF")

TASK_LABELS: dict[str, str] = {
    "search": "search around (S)",
    "displace": "displace movable objects (D)",
    "handle": "handle the object (H)",
}

#: The object's motion status, in the order the legends list them.
STATUS_COLOURS: dict[str, str] = {
    "move": "#DADADA",
    "stop_unsearched": "#F6D55C",
    "stop_displacing": "#F4A582",
    "stop_waiting": "#B2ABD2",
    "reached": "#4D4D4D",
}
UNKNOWN_STATUS_COLOUR = "#8DD3C7"
STATUS_NAMES: dict[str, str] = {
    "move": "move",
    "stop_unsearched": "stop1: unsearched area",
    "stop_displacing": "stop: displacing on the path",
    "stop_waiting": "stop2: waiting for a robot",
    "reached": "reached",
}

IDLE_COLOUR = "#FFFFFF"
NO_SENSING_COLOUR = "#777777"  # a shot no sensing instance aimed
OBJECT_COLOUR = "#F0E442"  # the truck: yellow, like no task
GRAY_CELL_COLOUR = "#9A9A9A"
KNOWN_REMOVABLE_COLOUR = "#A0522D"
KNOWN_FIXED_COLOUR = "#3A3A3A"
TRUTH_COLOUR = "#C8C8C8"


def task_colours(tasks: Iterable[str]) -> dict[str, str]:
    """A colour for every task: the built-in ones fixed, the others from the palette."""
    out: dict[str, str] = {}
    k = 0
    for task in tasks:
        if task in out:
            continue
        if task in TASK_COLOURS:
            out[task] = TASK_COLOURS[task]
        else:
            out[task] = FALLBACK_COLOURS[k % len(FALLBACK_COLOURS)]
            k += 1
    return out


def task_label(task: str) -> str:
    return TASK_LABELS.get(task, f"{task} ({task[:1].upper()})")


def status_colour(status: str) -> str:
    return STATUS_COLOURS.get(status, UNKNOWN_STATUS_COLOUR)


def status_name(status: str) -> str:
    return STATUS_NAMES.get(status, status)
