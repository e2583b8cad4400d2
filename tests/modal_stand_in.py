"""Driving a modal operator by hand: background Blender has no windows, so no timer events come and
no modal can run. The operator's own methods (its mix-in's too) go on a stand-in object; what they ask
of the window manager and the workspace is recorded."""

import sys
import types

import blender_env


class FakeWindowManager:
    def __init__(self):
        self.calls = []

    def progress_begin(self, low, high):
        self.calls.append(("progress_begin", low, high))

    def progress_update(self, value):
        self.calls.append(("progress", value))

    def progress_end(self):
        self.calls.append(("progress_end",))

    def event_timer_add(self, interval, window=None):
        self.calls.append(("timer_added", interval))
        return "timer"

    def event_timer_remove(self, timer):
        self.calls.append(("timer_removed", timer))

    def modal_handler_add(self, operator):
        self.calls.append(("modal_handler",))


class FakeWorkspace:
    def __init__(self):
        self.status = []

    def status_text_set(self, text):
        self.status.append(text)


def stand_in(bpy, cls, **attributes):
    """(an object with ``cls``'s methods and class attributes, a context of fake window manager and
    workspace over the current scene); ``op.reports`` collects what it reports."""
    package = blender_env.module_name()
    namespace = {"bl_idname": cls.bl_idname}
    for klass in reversed(cls.__mro__):
        if klass.__module__.startswith(package):
            namespace.update({n: v for n, v in vars(klass).items() if not n.startswith("__")})
    op = type(f"StandIn_{cls.__name__}", (), namespace)()
    op.reports = []
    op.report = lambda level, text: op.reports.append((set(level), text))
    vars(op).update(attributes)
    context = types.SimpleNamespace(
        window_manager=FakeWindowManager(), workspace=FakeWorkspace(), scene=bpy.context.scene, window=None
    )
    return op, context


def event(kind):
    return types.SimpleNamespace(type=kind)


def is_running(bl_idname):
    return sys.modules[f"{blender_env.module_name()}.modal"].is_running(bl_idname)


def end_run(op, context, how, message):
    """End a running modal by Esc (which reports ``message``) or as Blender does, through cancel()."""
    if how == "escape":
        assert op.modal(context, event("ESC")) == {'CANCELLED'}
        assert op.reports == [({'WARNING'}, message)]
    else:
        op.cancel(context)


def assert_nothing_left(context):
    """No timer, progress bar or status text stays behind, however the run ended."""
    assert ("timer_removed", "timer") in context.window_manager.calls
    assert context.window_manager.calls[-1] == ("progress_end",) and context.workspace.status[-1] is None
