# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene as the add-on sees it: its units, reading it into problems (character, routes, crowds), the
motion library, baking plans onto characters, and the objects the add-on owns in it (previews, bake
tracks) with their removal. Operators call these; nothing here is an operator."""
