# SPDX-License-Identifier: GPL-3.0-or-later
"""What the add-on's modal operators share, as bl_pkg's command mix-in does for its own: a timer that
drives the work in steps, the progress bar and status text while it runs, Esc to stop it, and the same
cleanup in ``cancel()`` when Blender ends the modal itself (a file is loaded, the window closes), so no
timer, progress or status text stays behind. Other operators ask here whether a run is in progress."""

PLAN_CROWD = "motion_planner.plan_crowd"  # Plan Crowd's bl_idname: Bake Crowd and Clear wait for its run
PLAN_PATH = "motion_planner.plan_path"  # Plan Path's: Bake and Clear wait for its run

_running = set()  # the bl_idnames of the modal runs in progress


def is_running(bl_idname):
    return bl_idname in _running


def refuse_while_running(cls, bl_idname, message):
    """For a poll: True, with ``message`` as the poll message, while the modal ``bl_idname`` runs."""
    if bl_idname in _running:
        cls.poll_message_set(message)
        return True
    return False


def crowd_being_planned(cls):
    """Whether Plan Crowd runs in the background (one run at a time, no bake of a plan still coming and
    no clearing under it); the poll message says so."""
    return refuse_while_running(cls, PLAN_CROWD, "The crowd is being planned (Esc cancels it)")


def path_being_planned(cls):
    """Whether Plan Path runs (a bake would bake the plan it is about to replace, a clear be undone by its
    result); the poll message says so."""
    return refuse_while_running(cls, PLAN_PATH, "A path is being planned (Esc cancels it)")


class ModalRun:
    """Mix-in for a modal operator whose work runs on a timer. The operator defines ``_advance(context)``
    (one step: (progress value, status text) while the work goes on, None once it is done),
    ``_finish(context)`` (the operator's result once done) and, where cancelling must end more than the
    modal, ``_stop()``; it starts the modal with ``_begin_modal``."""

    timer_interval = 0.01  # seconds between steps
    cancelled_message = "Cancelled"
    _timer = None

    def _begin_modal(self, context, total):
        """Register the run, show progress from 0 to ``total`` and start the timer."""
        _running.add(self.bl_idname)
        wm = context.window_manager
        wm.progress_begin(0, total)
        self._timer = wm.event_timer_add(self.timer_interval, window=context.window)
        wm.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def _stop(self):
        """End the work itself where it runs on (a thread); nothing for work done in the steps."""

    def _cleanup(self, context):
        _running.discard(self.bl_idname)
        self._stop()
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)

    def cancel(self, context):
        """Blender ends the modal (a file is loaded, the window closes): stop the work, leave no timer,
        progress or status text behind."""
        self._cleanup(context)

    def modal(self, context, event):
        if event.type == 'ESC':
            self._cleanup(context)
            self.report({'WARNING'}, self.cancelled_message)
            return {'CANCELLED'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        progress = self._advance(context)
        if progress is not None:
            value, text = progress
            context.window_manager.progress_update(value)
            if context.workspace is not None:
                context.workspace.status_text_set(f"{text} (Esc to cancel)")
            return {'RUNNING_MODAL'}
        self._cleanup(context)
        return self._finish(context)
