"""Writing files atomically: a temporary file in the same folder, fsync, rename,
so that a failed write leaves the old file intact."""

from __future__ import annotations

import io
import os
import tempfile

__all__ = ["atomic_write", "save_figure"]


def atomic_write(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically, with the permissions a normally
    created file would get (``mkstemp`` alone makes it 0600)."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".bsolid-", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def save_figure(fig, path, dpi=None) -> None:
    """Save a matplotlib Figure as PNG, SVG or PDF (by the extension),
    reproducibly (no dates, fixed SVG ids) and atomically."""
    import matplotlib

    ext = os.path.splitext(str(path))[1].lower()[1:]
    meta = {"Software": None} if ext == "png" else ({"Date": None} if ext == "svg" else {"CreationDate": None})
    buf = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "bsolid"}):
        fig.savefig(buf, format=ext, metadata=meta, **({} if dpi is None else {"dpi": dpi}))
    atomic_write(path, buf.getvalue())
