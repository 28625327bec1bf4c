"""The keyboard shortcuts of a demo window, one table per window: each row is what the
shortcut strip shows (the keys, what they do), the names the window presses for it
(``"w"``, ``"ctrl+z"``, ``"shift+left"``, ``"f11"``...), which the window's keyboard and a
script's ``key`` use alike, and the session's method that does it. The physical key of a name is found here, once, for every
window (:func:`physical_key`), so that a key is written in one row of one table.

May import: nothing of flowlight; imgui-bundle's key enum is passed in.
"""

from __future__ import annotations

from typing import NamedTuple


class Shortcut(NamedTuple):
    """One row of a window's shortcut table."""

    keys: str
    """The keys as the strip shows them (``"Ctrl+Z, U"``)."""
    action: str
    """What they do, as the strip shows it."""
    names: tuple[str, ...] = ()
    """The names pressed (lower case, modifiers first: ``"ctrl+shift+z"``); none for a
    row that only explains the mouse."""
    repeat: bool = False
    """Held down, the key repeats."""
    do: str = ""
    """The session's method that does it, called with the name pressed; "" for the
    window's own keys (Esc, F11, F12) and the mouse's rows."""


def actions(table) -> dict[str, str]:
    """Name -> the session method that does it, for every row of ``table`` that has one."""
    return {name: row.do for row in table if row.do for name in row.names}


def press(session, actions: dict[str, str], name: str) -> bool:
    """Do the shortcut ``name`` on ``session`` (its row's method, with the name);
    False where ``actions`` (:func:`actions`) has no such name."""
    method = actions.get(name)
    if method is None:
        return False
    getattr(session, method)(name)
    return True


# base name -> the imgui.Key members that give it (a letter or digit is its own member)
_KEYS = {
    "[": ("left_bracket",), "]": ("right_bracket",), ",": ("comma",), ".": ("period",), ";": ("semicolon",),
    "'": ("apostrophe",), "=": ("equal",), "-": ("minus", "keypad_subtract"), "+": ("keypad_add",),
    "left": ("left_arrow",), "right": ("right_arrow",), "up": ("up_arrow",), "down": ("down_arrow",),
    "pageup": ("page_up",), "pagedown": ("page_down",), "esc": ("escape",),
}


def base_name(name: str) -> str:
    """``name`` without its modifiers: ``"ctrl+shift+z"`` -> ``"z"``, ``"+"`` -> ``"+"``."""
    return name if name == "+" else name.rsplit("+", 1)[-1]


def physical_key(key_enum, base: str) -> list:
    """The members of imgui's ``Key`` enum that press the base name ``base``."""
    members = _KEYS.get(base, (f"_{base}" if base.isdigit() else base,))
    return [getattr(key_enum, member) for member in members]


def key_bindings(key_enum, table) -> list[tuple[object, str, bool]]:
    """(imgui key, base name, repeats) for every physical key the ``table``'s rows name,
    each once (it repeats where any row naming it does)."""
    repeats: dict[str, bool] = {}
    for row in table:
        for name in row.names:
            repeats[base_name(name)] = repeats.get(base_name(name), False) or row.repeat
    return [(key, base, repeat) for base, repeat in repeats.items() for key in physical_key(key_enum, base)]


def resolve(names, base: str, ctrl: bool, shift: bool) -> str:
    """The name the ``names`` of a table give ``base`` pressed with these modifiers, or
    "" where they give it none: with Ctrl only a Ctrl name (``ctrl+shift+z`` before
    ``ctrl+z``), else ``shift+NAME`` where listed, else the bare name."""
    if ctrl:
        tries = ([f"ctrl+shift+{base}"] if shift else []) + [f"ctrl+{base}"]
    else:
        tries = ([f"shift+{base}"] if shift else []) + [base]
    return next((name for name in tries if name in names), "")
