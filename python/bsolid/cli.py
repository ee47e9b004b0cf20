"""The ``bsolid`` command line.

``bsolid paper --out DIR`` writes the paper's Figures 1-9 and a gallery;
``bsolid demo`` prints the summary of the paper's examples. Bad input: a
one-line message on stderr and exit code 2, no traceback.
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["main"]


class _Progress:
    """A progress bar on a terminal, silence in a pipe."""

    def __init__(self, stream=sys.stderr):
        self.stream = stream
        self.tty = hasattr(stream, "isatty") and stream.isatty()

    def __call__(self, done, total, what):
        if not self.tty:
            return
        width = 30
        filled = int(width * done / max(total, 1))
        self.stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {what:<12}")
        if done == total:
            self.stream.write("\n")
        self.stream.flush()


def _cmd_paper(args):
    from . import paper

    files = paper.figures(args.out, fmt=args.format, progress=_Progress())
    print(f"wrote {len(files) - 1} figures and {files[-1]}")
    return 0


def _cmd_demo(args):
    from . import paper

    return paper.main()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="bsolid", description="B-spline and NURBS solids: pictures, files and the paper's examples.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("paper", help="write Figures 1-9 of the paper and an index.html gallery")
    p.add_argument("--out", required=True, help="output folder (created if missing)")
    p.add_argument("--format", default="png", choices=["png", "svg", "pdf"], help="picture format (default png)")
    p.set_defaults(func=_cmd_paper)
    d = sub.add_parser("demo", help="print the summary of the paper's examples")
    d.set_defaults(func=_cmd_demo)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, OSError) as exc:
        print(f"bsolid {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
