"""Shared figure style: one colour per avoidance command, in every figure."""

from __future__ import annotations

__all__ = ["ACTION_STYLE", "HELM_LABEL", "action_colour"]

#: Marker and colour of each avoidance command (port blue, starboard red, as the paper).
ACTION_STYLE: dict[str, tuple[str, str]] = {
    "left": ("<", "tab:blue"),
    "right": (">", "tab:red"),
    "up": ("^", "tab:green"),
    "down": ("v", "tab:orange"),
    "straight": ("o", "0.35"),
}

#: Label of the pings at which the helm (mission guidance) had control.
HELM_LABEL = "helm"

_OTHER = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def action_colour(name: str, index: int = 0) -> str:
    """Colour of a command name: the action's own, light grey for the helm, else a spare."""
    if name in ACTION_STYLE:
        return ACTION_STYLE[name][1]
    if name in (HELM_LABEL, ""):
        return "0.88"
    return _OTHER[index % len(_OTHER)]
