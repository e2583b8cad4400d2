# SPDX-License-Identifier: GPL-3.0-or-later
"""Text helpers for the panels (labels do not wrap by themselves)."""


def wrap(text, width):
    """``text`` in lines of at most ``width`` characters, broken between words."""
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return lines + ([line] if line else [])
