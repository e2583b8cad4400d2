# SPDX-License-Identifier: GPL-3.0-or-later
"""Animation data without the scene: reading and writing an action's channels, the bake's pose track and
foot locking, the demo rig's clips and the export formats. Nothing here reads the scene's settings."""
