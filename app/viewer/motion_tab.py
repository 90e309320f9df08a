"""The Motion tab: a motion played through the current design, and the built-in task table.

Issue "The clinician's view", items 3-4. Pick a built-in task (synthetic minimum-jerk motions
to published peak angles, marked so) or upload a motion file (CSV, OpenSim .mot/.sto); play,
pause or drag the time slider, and the upper arm and the mechanism move to the tracked joint
angles of that frame (the explorer's pose); plots of t1..t3 and of the singularity margin
over time mark the current time; the first failure is said in words. The numbers are those of
``yanarm motion --json`` (:mod:`yanarm_core.report.motion`).

Threads: GUI callbacks submit to the tab's own :class:`~app.viewer.worker.LatestValueWorker`
(analysis of the newest design and motion). Playback runs on one daemon thread that only
moves the time slider. ``_lock`` guards the motion, its analysis and the playing flag (the
report is a value replaced whole); ``_show_lock`` serialises showing a frame.
"""

from __future__ import annotations

import html
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import viser
import viser.uplot

from yanarm_core.body.sdf import ClearanceField
from yanarm_core.report.motion import analyse_spec_motion, motion_to_json, task_table
from yanarm_core.targets.motion_files import motion_from_bytes
from yanarm_core.targets.motions import TASK_NAMES, Motion, task_motion

from .state import SharedDesign
from .worker import SECONDARY_DEBOUNCE_S, LatestValueWorker

MOTION_TAB_LABEL = "Motion"
TASK_LABEL = "task (synthetic)"
UPLOADED = "(uploaded motion)"
UPLOAD_LABEL = "upload motion file"
PLAY_LABEL = "play"
PAUSE_LABEL = "pause"
TIME_LABEL = "time (s)"
#: Playback: slider updates per second (the client draws a few frames per second anyway).
PLAYBACK_HZ = 15.0
JOINT_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c")


def _literal(text: str) -> str:
    return html.escape(text, quote=True)


def _marker(t: np.ndarray, values: np.ndarray, i: int) -> np.ndarray:
    """A series that is NaN except at frame ``i`` (the current-time marker)."""
    out = np.full(len(t), np.nan)
    out[i] = values[i]
    return out


def failure_words(summary: dict[str, Any]) -> str:
    """The summary of a motion in one sentence."""
    f = summary["first_failure"]
    if f is None:
        return "**Feasible**: the design follows the whole motion."
    return f"**Fails** at frame {f['frame']} (t = {f['t_s']:.2f} s): {_literal(f['reason'])}."


def task_table_markdown(table: dict[str, Any]) -> str:
    """The ``motion --all-tasks`` rows as a markdown table (tasks are synthetic)."""
    rows = [
        "| task (synthetic) | feasible | first failure | min margin | min JL | peak speed |",
        "|---|---|---|---|---|---|",
    ]
    for r in table["tasks"]:
        f = r["first_failure"]
        jl = "-" if r["min_jl_m"] is None else f"{1000 * r['min_jl_m']:.0f} mm"
        first = "-" if f is None else f"{f['t_s']:.2f} s: {_literal(f['reason'])}"
        rows.append(
            f"| {r['task']} | {'yes' if r['feasible'] else 'no'} | "
            f"{first} | "
            f"{r['min_singularity_margin_deg']:.1f} deg | {jl} | "
            f"{r['max_joint_speed_deg_s']:.0f} deg/s |"
        )
    return "\n".join(rows)


def _now_series() -> viser.uplot.Series:
    """The red dot that marks the current time on a motion plot."""
    return viser.uplot.Series(
        label="now",
        stroke="#d62728",
        width=0,
        auto=False,
        points={"show": True, "size": 9, "fill": "#d62728"},
    )


class MotionTab:
    """The Motion tab on ``tabs``, following ``shared``; ``pose(theta)`` poses the explorer.

    Args:
        server: the viser server.
        tabs: the explorer's tab group.
        shared: the shared design.
        field: the body's clearance field (JL per frame), or None.
        pose: called with the tracked joint angles (rad) of the shown frame.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        tabs: viser.GuiTabGroupHandle,
        shared: SharedDesign,
        field: ClearanceField | None,
        pose: Callable[[np.ndarray], None],
    ) -> None:
        self.server = server
        self.shared = shared
        self.field = field
        self._pose = pose
        self._lock = threading.Lock()
        self._show_lock = threading.Lock()
        self._motion: Motion = task_motion(TASK_NAMES[0])
        self.report: dict[str, Any] | None = None
        self.table: dict[str, Any] | None = None
        self._playing = False
        self._player: threading.Thread | None = None
        self._motion_listeners: list[Callable[[], None]] = []
        gui = server.gui
        with tabs.add_tab(MOTION_TAB_LABEL, viser.Icon.PLAYER_PLAY):
            self.task = gui.add_dropdown(
                TASK_LABEL, TASK_NAMES + (UPLOADED,), initial_value=TASK_NAMES[0]
            )
            self.upload = gui.add_upload_button(
                UPLOAD_LABEL,
                icon=viser.Icon.UPLOAD,
                mime_type=".csv,.mot,.sto,text/csv,text/plain",
                hint="CSV time_s,plane_deg,elevation_deg,axial_deg or OpenSim .mot/.sto",
            )
            self.upload_note = gui.add_markdown("")
            self.play = gui.add_button(PLAY_LABEL, icon=viser.Icon.PLAYER_PLAY)
            self.time = gui.add_slider(TIME_LABEL, min=0.0, max=1.0, step=0.02, initial_value=0.0)
            self.summary = gui.add_markdown("analysing the motion ...")
            self.frame_text = gui.add_markdown("")
            empty = (np.zeros(2),) * 5
            self.joint_plot = gui.add_uplot(
                data=empty,
                series=(
                    viser.uplot.Series(label="t (s)"),
                    *(
                        viser.uplot.Series(label=f"t{k + 1} (deg)", stroke=c, width=2)
                        for k, c in enumerate(JOINT_COLORS)
                    ),
                    _now_series(),
                ),  # fmt: skip
                title="tracked joint angles",
                scales={"x": {"time": False, "auto": True}, "y": {"auto": True}},
                aspect=1.8,
            )
            self.margin_plot = gui.add_uplot(
                data=(np.zeros(2),) * 3,
                series=(
                    viser.uplot.Series(label="t (s)"),
                    viser.uplot.Series(label="singularity margin (deg)", stroke="#9467bd", width=2),
                    _now_series(),
                ),  # fmt: skip
                title="singularity margin",
                scales={"x": {"time": False, "auto": True}, "y": {"auto": True}},
                aspect=1.8,
            )
            with gui.add_folder("Built-in tasks"):
                self.task_table = gui.add_markdown("computing ...")
        self._worker: LatestValueWorker[float] = LatestValueWorker(
            self._analyse, name="yanarm-motion-tab"
        )
        self._wire()
        self._unsubscribe = shared.subscribe(lambda _spec: self._worker.submit(time.monotonic()))
        self._worker.submit(time.monotonic())

    # ------------------------------------------------------------------ GUI

    def _wire(self) -> None:
        @self.task.on_update
        def _(_: viser.GuiEvent) -> None:
            if self.task.value == UPLOADED:
                return
            self.set_motion(task_motion(self.task.value))

        @self.upload.on_upload
        def _(_: viser.GuiEvent) -> None:
            f = self.upload.value
            try:
                motion = motion_from_bytes(f.content, f.name)
            except ValueError as exc:
                self.upload_note.content = f"**Not loaded:** {_literal(str(exc))}"
                return
            self.upload_note.content = f"Loaded {_literal(f.name)}: {len(motion)} frames."
            self.task.value = UPLOADED
            self.set_motion(motion)

        self.play.on_click(lambda _: self.toggle_play())
        self.time.on_update(lambda _: self._show_time(float(self.time.value)))

    def set_motion(self, motion: Motion) -> None:
        """Show ``motion`` (from its start) and analyse it on the current design."""
        self.pause()
        with self._lock:
            self._motion = motion
            listeners = list(self._motion_listeners)
        self._worker.submit(time.monotonic())
        for listener in listeners:
            listener()

    def current_motion(self) -> Motion:
        """The motion the tab shows (a built-in task or the uploaded file)."""
        with self._lock:
            return self._motion

    def on_motion_change(self, listener: Callable[[], None]) -> None:
        """Call ``listener()`` after each new motion (the ROM tab's overlay follows it)."""
        with self._lock:
            self._motion_listeners.append(listener)

    def toggle_play(self) -> None:
        if self._playing:
            self.pause()
        else:
            self.start()

    def start(self) -> None:
        """Play from the slider's time (from the start when at the end)."""
        with self._lock:
            if self._playing:
                return
            self._playing = True
        self.play.label = PAUSE_LABEL
        self.play.icon = viser.Icon.PLAYER_PAUSE
        if self.time.value >= self.time.max - 1e-9:
            self.time.value = 0.0
        self._player = threading.Thread(
            target=self._play_loop, name="yanarm-motion-play", daemon=True
        )
        self._player.start()

    def pause(self) -> None:
        """Stop playback; returns once the playback thread has stopped moving the slider."""
        with self._lock:
            self._playing = False
            player = self._player
        if player is not None and player is not threading.current_thread():
            player.join(timeout=5.0)
        self.play.label = PLAY_LABEL
        self.play.icon = viser.Icon.PLAYER_PLAY

    def _play_loop(self) -> None:
        dt = 1.0 / PLAYBACK_HZ
        last = time.monotonic()
        while True:
            time.sleep(dt)
            with self._lock:
                if not self._playing:
                    return
            now = time.monotonic()
            t = min(float(self.time.value) + (now - last), float(self.time.max))
            last = now
            self.time.value = round(t, 3)  # fires _show_time
            if t >= self.time.max:
                with self._lock:
                    self._playing = False
                self.play.label = PLAY_LABEL
                self.play.icon = viser.Icon.PLAYER_PLAY
                return

    # ------------------------------------------------------------------ worker

    def _analyse(self, _submitted: float) -> None:
        """Worker thread: the motion analysed on the newest design and the built-in tasks'
        table, once the design (or motion) has stopped changing for ``SECONDARY_DEBOUNCE_S``."""
        if self._worker.wait_pending(SECONDARY_DEBOUNCE_S):
            return  # still changing: analysed when it pauses
        spec = self.shared.get()
        with self._lock:
            motion = self._motion
        try:
            report = motion_to_json(spec, motion, analyse_spec_motion(spec, motion, self.field))
        except ValueError as exc:
            self.summary.content = f"**Not analysed:** {_literal(str(exc))}"
            return
        with self._lock:
            self.report = report
        m = report["motion"]
        tag = " (synthetic)" if m["synthetic"] else ""
        t = np.array([f["t_s"] for f in report["frames"]])
        with self.server.atomic():
            self.summary.content = (
                f"{_literal(m['name'])}{tag}: {m['frames']} frames, {m['duration_s']:.2f} s. "
                + failure_words(report["summary"])
                + f" Max joint speed {report['summary']['max_joint_speed_deg_s']:.0f} deg/s, "
                f"min singularity margin {report['summary']['min_singularity_margin_deg']:.1f} deg."
            )
            self.time.max = float(t[-1])
            self.time.step = max(0.001, round(float(np.min(np.diff(t))), 3))
        # A new analysis redraws the plots and the frame text but leaves the arm where it is:
        # only the time slider (a drag, playback) poses the explorer.
        self._show_time(float(min(self.time.value, t[-1])), pose=False)
        if not self._worker.has_pending():
            self.table = task_table(spec, self.field)
            self.task_table.content = task_table_markdown(self.table)

    def _show_time(self, t_s: float, *, pose: bool = True) -> None:
        """Pose the arm and the mechanism at the frame of ``t_s`` and mark it in the plots.

        Called by the slider's callback (playback, a drag) and by the worker; ``_show_lock``
        keeps the text, the plots and the pose of one call together.
        """
        with self._show_lock:
            self._show_frame(t_s, pose)

    def _show_frame(self, t_s: float, pose: bool) -> None:
        with self._lock:
            report = self.report
        if report is None:
            return
        frames = report["frames"]
        t = np.array([f["t_s"] for f in frames])
        i = int(np.clip(np.searchsorted(t, t_s - 1e-9), 0, len(t) - 1))
        f = frames[i]
        theta = np.array([fr["theta_deg"] for fr in frames])
        margin = np.array([fr["singularity_margin_deg"] for fr in frames])
        jl = "-" if f["jl_m"] is None else f"{1000 * f['jl_m']:.0f} mm"
        with self.server.atomic():
            self.joint_plot.data = (
                t,
                theta[:, 0],
                theta[:, 1],
                theta[:, 2],
                _marker(t, theta[:, 0], i),
            )
            self.margin_plot.data = (t, margin, _marker(t, margin, i))
            self.frame_text.content = (
                f"frame {i} of {len(t)}, t = {f['t_s']:.2f} s: t1 {f['theta_deg'][0]:.1f}, "
                f"t2 {f['theta_deg'][1]:.1f}, t3 {f['theta_deg'][2]:.1f} deg; margin "
                f"{f['singularity_margin_deg']:.1f} deg; JL {jl}"
                + (f"; **{_literal(f['failure'])}**" if f["failure"] else "")
            )
        if pose:
            self._pose(np.radians(f["theta_deg"]))

    def wait_idle(self, timeout: float | None = 30.0) -> bool:
        return self._worker.wait_idle(timeout)

    def close(self) -> None:
        self.pause()
        self._unsubscribe()
        self._worker.close()
