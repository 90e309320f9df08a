"""The ROM tab: the reachable ROM map of the current design and the joint limits.

Issue "The clinician's view", items 1-2. The tab shows the map of
:func:`yanarm_core.report.rom.rom_report` as ``app.rom_plot`` draws it (the PNG of
``yanarm rom --png``), with the coverage of the chosen targets and how it is weighted, and,
in 3-D, the reachable elbow directions as points on a sphere about the shoulder coloured by the
share of axial rotations reached (a toggle). The Limits folder edits the design's
``joint_limits_deg`` (optimum, none, or three ranges initialised from the optimum). Two
toggles overlay the needed ROM on the map (``yanarm rom --overlay``): the design's current
target poses, numbered, and the Motion tab's current motion as its path, each with what the
design does not reach marked and, for the motion, whether the tracked branch follows it.

Threads: GUI callbacks only read handles and submit to the tab's own
:class:`~app.viewer.worker.LatestValueWorker`, which computes the newest design only (a map
takes a few hundred ms, so it never blocks the sliders' worker). The handles are viser's
(safe to assign from any thread); the tab keeps no other shared state but ``latest``, an
immutable report replaced by the worker.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from app.rom_plot import coverage_caption, rom_image
from yanarm_core.design.limits import resolve_joint_limits
from yanarm_core.design.spec import DesignSpec
from yanarm_core.kinematics.mechanism import DEFAULT_UPPER_ARM_LENGTH_M
from yanarm_core.report.rom import rom_report
from yanarm_core.report.rom_overlay import Overlay, overlay_caption
from yanarm_core.targets.motions import Motion
from yanarm_core.targets.poses import PRESETS, REGIONS, named_pose_set

from .state import SharedDesign
from .worker import SECONDARY_DEBOUNCE_S, LatestValueWorker

#: Labels (stable hooks for the browser tests and app/viewer/README.md).
ROM_TAB_LABEL = "ROM"
ROM_TARGETS_LABEL = "ROM targets"
SHOW_CAP_LABEL = "show reachable directions in 3-D"
OVERLAY_POSES_LABEL = "overlay the target poses"
OVERLAY_MOTION_LABEL = "overlay the Motion tab's motion"
LIMITS_MODE_LABEL = "joint limits"
LIMIT_LABELS = ("t1 limits (deg)", "t2 limits (deg)", "t3 limits (deg)")
LIMITS_CUSTOM = "custom"
#: The page's map: 4 deg directions (a quarter of the CLI's cells: quick to redraw while the
#: sliders move) and the CLI's 19 axial rotations.
VIEW_GRID_DEG = 4.0
VIEW_AXIAL_DEG = (-90.0, 90.0, 10.0)
#: Limit sliders span -180..360 so an interval that wraps through 180 (e.g. 170..190) fits.
LIMIT_SLIDER_DEG = (-180.0, 360.0)
#: The sphere cap sits at the elbow (upper-arm length about the shoulder).
CAP_RADIUS_M = DEFAULT_UPPER_ARM_LENGTH_M
CAP_POINT_SIZE_M = 0.012
CAP_NODE = "/rom/reachable_directions"


def viridis_colors(values: np.ndarray) -> np.ndarray:
    """``(N, 3)`` uint8 colours of shares in [0, 1] (matplotlib's viridis, as the map)."""
    from matplotlib import colormaps

    return (colormaps["viridis"](np.clip(values, 0.0, 1.0))[:, :3] * 255).astype(np.uint8)


def cap_points(report: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Elbow positions ``(M, 3)`` in J of the directions with a reachable axial rotation, and
    their colours. Direction ``Rz(plane) Ry(elev) (0, 0, -1)`` (CONVENTIONS)."""
    planes = np.radians(report["planes_deg"])
    elevs = np.radians(report["elevations_deg"])
    share = np.asarray(report["reachable_fraction"], dtype=float)  # (E, P)
    E, P = np.meshgrid(elevs, planes, indexing="ij")
    keep = share > 0
    e, p = E[keep], P[keep]
    pts = CAP_RADIUS_M * np.stack([-np.sin(e) * np.cos(p), -np.sin(e) * np.sin(p), -np.cos(e)], -1)
    return pts, viridis_colors(share[keep])


class RomTab:
    """The ROM tab on ``tabs``, following ``shared`` (module doc)."""

    def __init__(
        self, server: viser.ViserServer, tabs: viser.GuiTabGroupHandle, shared: SharedDesign
    ) -> None:
        self.server = server
        self.shared = shared
        self.latest: dict[str, Any] | None = None
        self._motion: Callable[[], Motion] | None = None
        gui = server.gui
        with tabs.add_tab(ROM_TAB_LABEL, viser.Icon.WORLD):
            self.targets = gui.add_dropdown(
                ROM_TARGETS_LABEL, REGIONS + PRESETS, initial_value="adl-gates"
            )
            self.caption = gui.add_markdown("computing the reachable ROM ...")
            self.image = gui.add_image(
                np.full((60, 100, 3), 235, np.uint8), label="reachable ROM map"
            )
            self.show_cap = gui.add_checkbox(SHOW_CAP_LABEL, initial_value=False)
            self.overlay_poses = gui.add_checkbox(OVERLAY_POSES_LABEL, initial_value=False)
            self.overlay_motion = gui.add_checkbox(OVERLAY_MOTION_LABEL, initial_value=False)
            with gui.add_folder("Limits"):
                self.limits_mode = gui.add_dropdown(
                    LIMITS_MODE_LABEL, ("optimum", "none", LIMITS_CUSTOM), initial_value="optimum"
                )
                self.limit_sliders = tuple(
                    gui.add_multi_slider(
                        label,
                        min=LIMIT_SLIDER_DEG[0],
                        max=LIMIT_SLIDER_DEG[1],
                        step=1.0,
                        initial_value=(-180.0, 180.0),
                    )
                    for label in LIMIT_LABELS
                )
                self.limits_note = gui.add_markdown("")
        self.cap = server.scene.add_point_cloud(
            CAP_NODE,
            points=np.zeros((1, 3)),
            colors=np.zeros((1, 3), np.uint8),
            point_size=CAP_POINT_SIZE_M,
            point_shape="circle",
            visible=False,
        )
        self._echo = False
        self._worker: LatestValueWorker[DesignSpec] = LatestValueWorker(
            self._render, name="yanarm-rom-tab"
        )
        self._wire()
        self._unsubscribe = shared.subscribe(self._on_design)
        self._on_design(shared.get())

    def _wire(self) -> None:
        self.targets.on_update(lambda _: self.refresh())
        self.overlay_poses.on_update(lambda _: self.refresh())
        self.overlay_motion.on_update(lambda _: self.refresh())
        self.show_cap.on_update(lambda _: setattr(self.cap, "visible", self._cap_visible()))

        @self.limits_mode.on_update
        def _(event: viser.GuiEvent) -> None:
            if self._echo:
                return
            mode = self.limits_mode.value
            if mode == LIMITS_CUSTOM:
                self._set_limits(event.client, [list(s.value) for s in self.limit_sliders])
            else:
                self._set_limits(event.client, mode)

        for slider in self.limit_sliders:

            @slider.on_update
            def _(event: viser.GuiEvent) -> None:
                if self._echo:
                    return
                self._set_limits(event.client, [list(s.value) for s in self.limit_sliders])

    def _set_limits(self, client: viser.ClientHandle | None, value: Any) -> None:
        try:
            self.shared.update({"joint_limits_deg": value}, merge="gui:joint_limits")
            self.limits_note.content = ""
        except ValueError as exc:
            # Beside the control, and the design keeps its limits.
            self.limits_note.content = f"**Not applied:** {_literal(str(exc))}"
            self._show_limits(self.shared.get())

    def follow_motion(self, motion: Callable[[], Motion]) -> None:
        """Take the motion to overlay from ``motion()`` (the Motion tab's current one)."""
        self._motion = motion
        self.refresh()

    def motion_changed(self) -> None:
        """The Motion tab has a new motion: redraw if it is overlaid."""
        if self.overlay_motion.value:
            self.refresh()

    def refresh(self) -> None:
        """Redraw the map of the current design (an overlay or the targets changed)."""
        self._worker.submit(self.shared.get())

    def _overlays(self, spec: DesignSpec) -> tuple[Overlay, ...]:
        out = []
        if self.overlay_poses.value:
            out.append(Overlay(f"target poses ({spec.poses.source})", poses=spec.poses))
        if self.overlay_motion.value and self._motion is not None:
            m = self._motion()
            out.append(
                Overlay(m.source if m.source.startswith("task:") else f"motion:{m.name}", motion=m)
            )
        return tuple(out)

    def _cap_visible(self) -> bool:
        return bool(self.show_cap.value) and self.latest is not None

    def _on_design(self, spec: DesignSpec) -> None:
        self._show_limits(spec)
        self._worker.submit(spec)

    def _show_limits(self, spec: DesignSpec) -> None:
        """Limits of the design in the Limits folder; named limits show their intervals."""
        self._echo = True
        try:
            limits = spec.joint_limits
            self.limits_mode.value = limits if isinstance(limits, str) else LIMITS_CUSTOM
            try:
                iv = np.degrees(resolve_joint_limits(spec))
            except ValueError:
                return  # an infeasible optimum: the map says why
            for slider, (lo, hi) in zip(self.limit_sliders, iv, strict=True):
                if hi > LIMIT_SLIDER_DEG[1]:
                    lo, hi = lo - 360.0, hi - 360.0
                value = (round(float(lo), 1), round(float(hi), 1))
                if tuple(slider.value) != value:
                    slider.value = value
        finally:
            self._echo = False

    def _render(self, spec: DesignSpec) -> None:
        """Worker thread: the map of the newest design, then the image, caption and cap, once
        the design has stopped changing for ``SECONDARY_DEBOUNCE_S``."""
        if self._worker.wait_pending(SECONDARY_DEBOUNCE_S):
            return  # still changing: the newest design is drawn when it pauses
        spec = self.shared.get()  # newest, even if an older one was queued
        targets = named_pose_set(self.targets.value, axial=spec.axial)
        try:
            report = rom_report(
                spec,
                targets,
                step=math.radians(VIEW_GRID_DEG),
                axial=tuple(math.radians(v) for v in VIEW_AXIAL_DEG),  # type: ignore[arg-type]
                overlays=self._overlays(spec),
            )
        except ValueError as exc:
            self.caption.content = f"**No ROM map:** {_literal(str(exc))}"
            self.cap.visible = False
            return
        image = rom_image(report)
        points, colors = cap_points(report)
        self.latest = report
        with self.server.atomic():
            self.image.image = image
            self.caption.content = (
                f"{_literal(coverage_caption(report['coverage']))}. Map: share of axial rotations "
                f"{VIEW_AXIAL_DEG[0]:g}..{VIEW_AXIAL_DEG[1]:g} deg reached at each arm direction "
                f"({VIEW_GRID_DEG:g} deg grid; `yanarm rom` for 2 deg)."
                + "".join(
                    f"<br>Overlay {_literal(overlay_caption(o))}." for o in report["overlays"]
                )
            )
            if len(points):
                self.cap.points = points
                self.cap.colors = colors
            self.cap.visible = self._cap_visible() and len(points) > 0
        self.server.flush()

    def wait_idle(self, timeout: float | None = 30.0) -> bool:
        return self._worker.wait_idle(timeout)

    def close(self) -> None:
        self._unsubscribe()
        self._worker.close()


def _literal(text: str) -> str:
    """``text`` shown literally in markdown: HTML special characters as entities."""
    import html

    return html.escape(text, quote=True)
