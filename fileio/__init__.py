"""fileio: small file helpers shared by every package (stdlib only, Drake-free).

:mod:`fileio.atomic` - write a file atomically (a temporary file in the same folder, then
``os.replace``), so a reader never sees a half-written file and a failure leaves the old one.
"""

from fileio.atomic import atomic_path, open_atomic, write_bytes, write_text

__all__ = ["atomic_path", "open_atomic", "write_bytes", "write_text"]
