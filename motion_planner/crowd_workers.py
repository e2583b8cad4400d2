"""Crowd planning on several processes: prioritized planning, with the characters next in the order
planned ahead on worker processes while the ones before them are still being planned.

Character m in the order is planned on a worker against the plans of those up to m - P (P workers), with
the ones between known to be planned but not where they go (their start poses end at their start_time,
as they do once their paths are in). That is less than the one-process planner would plan it against:
the plan is kept only where, once every character before it is in, it reached its goal, keeps clear of
them all and can still stand for ever where it ends (the test that keeps a plan from an earlier round); otherwise it is
planned again, here, against them all. A kept plan is thus as clear of the others as the one-process
planner makes it, and within the same weight of the cheapest: the cheapest against fewer obstacles costs
no more. Which plans are kept can differ from run to run (a race, a time limit): one process gives
the same plans every run.

Workers are plain ``python -c`` subprocesses of ``sys.executable`` (inside Blender, its Python) speaking
pickled messages over their stdin and stdout; a worker that cannot start or dies leaves its characters to
this process. Nothing here imports bpy.
"""

import collections
import dataclasses
import io
import os
import pickle
import queue
import struct
import subprocess
import sys
import threading
import time
import traceback

from .crowd_round import RoundIndex, cancelled_entry, kept, plan_character

# numpy's BLAS held to one thread: each worker is one core's worth, and BLAS threads would fight each other
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

PACKAGE = __package__  # "motion_planner", or the extension's "bl_ext.<repository>.<id>.motion_planner"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # where the package is found
BOOT = "import sys; sys.path.insert(0, sys.argv[1]); from motion_planner.crowd_workers import serve; serve(sys.argv[2])"
MIN_CHARACTERS = 4  # fewer plan on this process: starting workers costs more than they would save
WINDOW_PER_WORKER = 1  # characters planned ahead per worker (more: more of them planned again)
CANCEL_POLL = 0.05  # s between looks at the cancel flag while waiting for a worker
RACE_AFTER = 0.25  # s a character's turn waits for its plan ahead before this process plans it too
_HEADER = struct.Struct("<Q")


def default_workers():
    """One worker per core, at most 8."""
    return max(1, min(8, os.cpu_count() or 1))


def _send(stream, message):
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_HEADER.pack(len(data)) + data)
    stream.flush()


def _read(stream, size):
    data = b""
    while len(data) < size:
        part = stream.read(size - len(data))
        if not part:
            return None
        data += part
    return data


def _receive(stream, unpickler=pickle.Unpickler):
    """The next message, or None at the end of the stream."""
    header = _read(stream, _HEADER.size)
    if header is None:
        return None
    data = _read(stream, _HEADER.unpack(header)[0])
    if data is None:
        return None
    return unpickler(io.BytesIO(data)).load()


# --- the worker ---------------------------------------------------------------------------------


def _unpickler_from(parent_package):
    """An Unpickler that finds the parent's classes here, where the package may be named otherwise."""
    prefix = parent_package + "."

    class Unpickler(pickle.Unpickler):
        def find_class(self, module, name):
            if module == parent_package or module.startswith(prefix):
                module = PACKAGE + module[len(parent_package) :]
            return super().find_class(module, name)

    return Unpickler


def serve(parent_package):
    """A worker's loop: messages in on stdin, plans out on stdout (anything printed goes to stderr)."""
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    unpickler = _unpickler_from(parent_package)
    inbox = queue.Queue()
    cancelled = threading.Event()
    abandoned = set()  # (round, position) the parent planned itself meanwhile

    def read():
        while True:
            message = _receive(sys.stdin.buffer, unpickler)
            if message is not None and message[0] == "cancel":
                cancelled.set()
                continue
            if message is not None and message[0] == "abandon":
                abandoned.add(message[1:])
                continue
            inbox.put(message)
            if message is None:
                return

    threading.Thread(target=read, daemon=True).start()
    crowd = state = None
    speed = box = reach = None
    while True:
        message = inbox.get()
        if message is None or message[0] == "stop":
            out.close()
            os._exit(0)  # the reader still waits on stdin: an exit that waits for it would hang or abort
        kind = message[0]
        if kind == "crowd":
            _, crowd, speed, box, reach = message
        elif kind == "round":
            state = RoundIndex(crowd, box, reach)
        elif kind == "plan":
            _, round_number, position, i, commits, passed = message
            for j, entry in commits:
                state.commit(j, entry)
            for j in passed:
                state.passed_on(j)
            task = (round_number, position)

            def stop(task=task):
                return cancelled.is_set() or task in abandoned

            try:
                entry = plan_character(crowd, state.index, i, speed, stop)
            except Exception:  # this process plans it again, and shows the bug there
                _send(out, ("error", round_number, position, traceback.format_exc()))
            else:
                _send(out, ("planned", round_number, position, entry))


# --- the pool -----------------------------------------------------------------------------------


class _Worker:
    def __init__(self, process, inbox):
        self.process = process
        self.known = 0  # positions of the order whose plans it has been sent this round
        self.busy = None  # the position it is planning
        self.alive = True
        threading.Thread(target=self._read, args=(inbox,), daemon=True).start()

    def _read(self, inbox):
        while True:
            try:
                message = _receive(self.process.stdout)
            except Exception:
                message = None
            inbox.put((self, message))
            if message is None:
                return

    def send(self, message):
        try:
            _send(self.process.stdin, message)
        except OSError:  # it died: its reader says so
            self.alive = False


class WorkerPool:
    """``count`` worker processes that hold the crowd; :meth:`plan_round` plans one round on them."""

    def __init__(self, crowd, count, speed, box, reach):
        self.inbox = queue.Queue()
        self.workers = []
        self.round = 0
        environment = dict(os.environ, **ONE_THREAD)
        payload = ("crowd", dataclasses.replace(crowd), speed, box, reach)  # without its planner cache
        try:
            for _ in range(count):
                try:
                    process = subprocess.Popen(
                        [sys.executable, "-c", BOOT, ROOT, PACKAGE],
                        stdin=subprocess.PIPE,
                        stdout=subprocess.PIPE,
                        env=environment,
                    )
                except OSError:
                    break
                worker = _Worker(process, self.inbox)
                self.workers.append(worker)
                worker.send(payload)
        except BaseException:
            self.close()
            raise

    @property
    def size(self):
        return len(self.workers)

    def cancel(self):
        for worker in self.workers:
            worker.send(("cancel",))

    def close(self):
        for worker in self.workers:
            worker.send(("cancel",))  # a search still running ends at once
            worker.send(("stop",))
        deadline = time.monotonic() + 2.0
        for worker in self.workers:
            try:
                worker.process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                worker.process.kill()
                worker.process.wait()
            for stream in (worker.process.stdin, worker.process.stdout):
                try:
                    stream.close()
                except OSError:
                    pass
        self.workers = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def plan_round(self, crowd, order, previous, speed, box, reach, progress=None, cancel=None):
        """What ``crowd_round.plan_round`` answers, with the characters next in the order planned ahead."""
        self.round += 1
        for worker in self.workers:
            worker.known, worker.busy = 0, None
            worker.send(("round",))
        work = _Round(self, crowd, order, previous, speed, (box, reach), cancel)
        entries = work.run(progress)
        self.replanned = work.replanned
        return entries, work.cancelled


class _Round:
    """One round on the pool. Position m of the order is planned on a worker knowing the plans of
    positions up to m - ``window`` (the others before it as planned, their paths not known); its plan is
    kept once the ones before it are in where it keeps clear of them, else planned again here. Where a
    plan ahead is still running when its turn comes, this process plans it too, knowing everything, and
    takes whichever comes first and holds."""

    def __init__(self, pool, crowd, order, previous, speed, space, cancel):
        self.pool, self.crowd, self.order, self.speed, self.space = pool, crowd, order, speed, space
        self.state = RoundIndex(crowd, *space)
        self.previous, self.user_cancel = previous, cancel
        self.window = WINDOW_PER_WORKER * max(1, pool.size)
        self.committed = []  # the entries kept, by position
        self.results = {}  # position -> entry planned ahead
        self.lost = set()  # positions a worker could not plan
        self.reused = {m for m, i in enumerate(order) if (previous.get(i) or {}).get("status") == "found"}
        self.waiting = collections.deque(m for m in range(len(order)) if m not in self.reused)
        self.cancelled = False
        self.replanned = 0  # plans made ahead and not kept

    def abandon(self, positions):
        """Tell the workers still planning these positions that their plans are no longer wanted."""
        for worker in self.pool.workers:
            if worker.busy in positions:
                worker.send(("abandon", self.pool.round, worker.busy))

    def knowledge(self, m):
        """How many positions before m the worker planning it is told the plans of."""
        return max(0, m - self.window + 1)

    def dispatch(self):
        for worker in self.pool.workers:
            if not self.waiting or self.knowledge(self.waiting[0]) > len(self.committed):
                return
            if not worker.alive or worker.busy is not None:
                continue
            m = self.waiting.popleft()
            c = self.knowledge(m)
            commits = [(self.order[j], self.committed[j]) for j in range(worker.known, c)]
            worker.known, worker.busy = c, m
            worker.send(("plan", self.pool.round, m, self.order[m], commits, self.order[c:m]))

    def poll_cancel(self):
        if not self.cancelled and self.user_cancel is not None and self.user_cancel():
            self.cancelled = True
            self.pool.cancel()
        return self.cancelled

    def take(self, timeout):
        """Take in one message from a worker, waiting up to ``timeout`` s for it."""
        try:
            worker, message = self.pool.inbox.get(timeout=timeout)
        except queue.Empty:
            return
        if message is None:  # it died
            worker.alive = False
            if worker.busy is not None:
                self.lost.add(worker.busy)
            worker.busy = None
            return
        kind, round_number, position = message[:3]
        if round_number != self.pool.round:
            return
        worker.busy = None
        if position < len(self.committed):  # planned here meanwhile
            return
        if kind == "planned":
            self.results[position] = message[3]
        else:
            self.lost.add(position)

    def drain(self):
        """Take in what workers sent meanwhile, and give the free ones their next characters."""
        while not self.pool.inbox.empty():
            self.take(0.0)
        self.dispatch()

    def holds(self, h, entry):
        """Whether a plan made ahead for position h may be kept now that those before it are in: it was
        planned against everything but the paths of the positions between its worker's knowledge and h,
        so it is tested against those alone."""
        c = self.knowledge(h)
        if c == h:
            return True
        if entry["status"] != "found":  # its search may have ended on a limit this process would not meet
            return False
        between = RoundIndex(self.crowd, *self.space, ghosts=False)
        for j in range(c, h):
            between.commit(self.order[j], self.committed[j])
        return between.reusable(self.order[h], entry, self.speed)

    def here(self, h, racing):
        """Position h planned on this process against everything before it; ``racing``: a worker still
        plans it ahead, and its plan is taken instead where it comes first and holds."""
        won = None

        def stop():
            nonlocal won, racing
            if not self.pool.inbox.empty():
                self.drain()
            if racing and h in self.results:
                racing = False
                entry = self.results.pop(h)
                if self.holds(h, entry):
                    won = entry
                    return True
                self.replanned += 1
            return self.poll_cancel()

        entry = plan_character(self.crowd, self.state.index, self.order[h], self.speed, stop)
        if won is not None:
            return won
        if racing:  # this process came first
            self.abandon({h})
        return entry

    def head(self, h):
        """The entry kept for position h, once every position before it is in."""
        i, started = self.order[h], time.perf_counter()
        character = self.crowd.characters[i]
        if h in self.reused:
            entry = self.previous[i]
            if self.state.reusable(i, entry, self.speed):
                return kept(entry, started)
            if self.cancelled:
                return kept(cancelled_entry(character), started)
            return self.here(h, False)
        race_at = started + RACE_AFTER
        while h not in self.results and h not in self.lost and not self.poll_cancel():
            in_flight = h not in self.waiting and any(w.alive for w in self.pool.workers)
            if not in_flight or (self.knowledge(h) < h and time.perf_counter() > race_at):
                break
            self.take(CANCEL_POLL)
            self.dispatch()
        if self.cancelled:
            return kept(cancelled_entry(character), started)
        if h in self.results:
            entry = self.results.pop(h)
            if self.holds(h, entry):
                return entry
            self.replanned += 1
            return self.here(h, False)
        racing = h not in self.waiting and h not in self.lost
        if h in self.waiting:
            self.waiting.remove(h)
        return self.here(h, racing)

    def run(self, progress):
        entries = {}
        for h, i in enumerate(self.order):
            entry = self.head(h)
            self.cancelled = self.cancelled or entry["status"] == "cancelled"
            self.state.commit(i, entry)
            entries[i] = entry
            self.committed.append(entry)
            self.drain()
            if progress is not None:
                progress(h + 1, len(self.order), self.crowd.characters[i].name)
        self.abandon(set(range(len(self.order))))  # plans ahead still running lost their races
        while any(w.busy is not None and w.alive for w in self.pool.workers):  # nothing left running
            self.take(CANCEL_POLL)
            self.poll_cancel()
        return entries
