# SPDX-License-Identifier: GPL-3.0-or-later
"""Where every section of the panel lives: the 3D viewport's sidebar, tab "Motion Planner"."""

PANEL_CATEGORY = "Motion Planner"


class SidebarPanel:
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = PANEL_CATEGORY
