"""fileio: small file helpers shared by every package (stdlib only, Drake-free).

:mod:`fileio.atomic` - write a file atomically (a temporary file in the same folder, then
``os.replace``), so a reader never sees a half-written file and a failure leaves the old one.
:mod:`fileio.errors` - :class:`UserError`, the one type of a user's mistake (a bad file or flag);
:mod:`fileio.json_out` - JSON that is always valid (non-finite numbers written as null).
"""

from fileio.atomic import atomic_path, open_atomic, write_bytes, write_text
from fileio.errors import UserError, where
from fileio.json_out import finite_json, write_json

__all__ = ["UserError", "atomic_path", "finite_json", "open_atomic", "where", "write_bytes",
           "write_json", "write_text"]
