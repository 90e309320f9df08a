"""``yanarm snapshot``: render the explorer headless to PNG (README screenshot, CI pipelines).

One design (``--design``, ``--out``) or many (``--designs FILE --out-dir DIR``: one server,
one browser, one PNG per design named by its ``name`` or its index). ``--compare REF.png``
(a folder of references with ``--designs``) compares the 3-D scene with the reference and
exits 1 when more than ``--tolerance`` of its pixels differ, writing ``NAME-diff.png`` beside
the picture.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

from .cmd_serve import add_body_option, settings_from_args

#: Default image size (pixels): wide enough for the scene next to the control panel.
DEFAULT_WIDTH, DEFAULT_HEIGHT = 1280, 800
#: Characters kept in a file name made from a design's name.
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def register(subparsers: Any) -> None:
    from ..snapshot import SNAPSHOT_MAX_DIFFERING

    p = subparsers.add_parser(
        "snapshot",
        help="render the explorer in headless chromium to PNG",
        description="Start the explorer on a free loopback port, open it in Debian's chromium "
        "(driven by Playwright, no browser download), wait for the scene and write the PNG. "
        "With --designs: one server and one browser for many designs, one PNG each.",
    )
    p.add_argument("--design", metavar="FILE", help="design JSON file (default design if absent)")
    p.add_argument("--out", metavar="FILE.png", help="PNG file to write (one design)")
    p.add_argument(
        "--designs",
        metavar="FILE",
        help="JSON lines of design objects (over --design); one PNG each in --out-dir, "
        "named by the object's name or its index",
    )
    p.add_argument("--out-dir", metavar="DIR", help="folder for the --designs pictures")
    p.add_argument(
        "--compare",
        metavar="REF",
        help="reference PNG (a folder of them with --designs): exit 1 when the 3-D scene differs",
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=SNAPSHOT_MAX_DIFFERING,
        metavar="FRACTION",
        help="share of scene pixels allowed to differ (default %(default)s)",
    )
    p.add_argument("--width", type=int, default=DEFAULT_WIDTH, help="pixels (default %(default)s)")
    p.add_argument(
        "--height", type=int, default=DEFAULT_HEIGHT, help="pixels (default %(default)s)"
    )
    add_body_option(p)
    p.add_argument("--cache-dir", metavar="DIR", help="where the body's distance grid is cached")
    p.set_defaults(func=run)


def file_stem(name: Any, index: int) -> str:
    """A file name stem for a design: its ``name`` made file-safe, else its index."""
    if isinstance(name, str) and _UNSAFE.sub("-", name).strip("-."):
        return _UNSAFE.sub("-", name).strip("-.")
    return f"{index:04d}"


def jobs_from_args(args: argparse.Namespace, base: dict[str, Any]) -> list[Any]:
    """The pictures to take: one design, or each row of ``--designs`` over the base design."""
    from yanarm_core.design.spec import merge_design_json

    from ..snapshot import SnapshotJob, check_out_path

    if args.designs is None:
        if args.out is None or args.out_dir is not None:
            raise ValueError("out: give --out FILE.png (or --designs FILE with --out-dir DIR)")
        return [SnapshotJob(base, check_out_path(Path(args.out)))]
    if args.out_dir is None or args.out is not None:
        raise ValueError("out-dir: --designs writes one PNG per design into --out-dir DIR")
    from .design_rows import read_design_rows

    out_dir = Path(args.out_dir)
    if not out_dir.is_dir():
        raise ValueError(f"out-dir: folder {str(out_dir)!r} does not exist")
    jobs, seen = [], set()
    for k, row in enumerate(read_design_rows(args.designs)):
        stem = file_stem(row.get("name"), k)
        if stem in seen:
            raise ValueError(f"designs: two designs would both be written to {stem}.png")
        seen.add(stem)
        design = merge_design_json(base, {key: v for key, v in row.items() if key != "name"})
        jobs.append(SnapshotJob(design, out_dir / f"{stem}.png"))
    return jobs


def references(args: argparse.Namespace, jobs: list[Any]) -> list[Path] | None:
    """The reference PNG of each job, or None without ``--compare``."""
    if args.compare is None:
        return None
    ref = Path(args.compare)
    refs = [ref / job.out.name for job in jobs] if args.designs else [ref]
    for r in refs:
        if not r.is_file():
            raise ValueError(f"compare: reference {str(r)!r} does not exist")
    return refs


def run(args: argparse.Namespace) -> int:
    from yanarm_core.design.spec import design_spec_from_json, design_spec_to_json

    from ..snapshot import check_size, check_tolerance, compare_scene, render_snapshots
    from ..web import design_from_settings

    check_size(args.width, args.height)
    tolerance = check_tolerance(args.tolerance)
    settings = settings_from_args(argparse.Namespace(**{**vars(args), "port": 0}))
    base = design_spec_to_json(design_from_settings(settings))
    jobs = jobs_from_args(args, base)
    for job in jobs:  # every design checked before the server starts
        design_spec_from_json({k: v for k, v in job.design.items() if k != "body"})
    refs = references(args, jobs)
    try:
        result = render_snapshots(
            settings,
            jobs,
            args.width,
            args.height,
            on_written=lambda k, path: print(f"wrote {path} ({args.width}x{args.height})"),
        )
    except (RuntimeError, OSError) as exc:  # the browser or the page failed: not the input
        print(f"yanarm snapshot: failed: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 1
    t = result.timings
    later = f", {t['design'] / (len(jobs) - 1):.2f} s per later design" if len(jobs) > 1 else ""
    print(
        f"{t['total']:.1f} s: server {t['server']:.1f} s, browser {t['browser']:.1f} s (in "
        f"parallel), first render {t['first_render']:.1f} s (page {t['page']:.1f} s, design "
        f"shown {t['shown']:.1f} s), settle {t['settle']:.1f} s{later}"
    )
    if refs is None:
        return 0
    failed = 0
    for job, png, ref in zip(jobs, result.pngs, refs, strict=True):
        c = compare_scene(png, ref.read_bytes(), result.clip, tolerance)
        diff_path = job.out.with_name(job.out.stem + "-diff.png")
        if c.matches:
            diff_path.unlink(missing_ok=True)
            print(f"{job.out.name}: matches {ref} ({c.fraction:.4f} of the scene differs)")
        else:
            failed += 1
            diff_path.write_bytes(c.diff_png)
            print(
                f"{job.out.name}: DIFFERS from {ref}: {c.fraction:.4f} of the scene differs "
                f"(tolerance {tolerance:g}); wrote {diff_path}",
                file=sys.stderr,
            )
    return 1 if failed else 0
