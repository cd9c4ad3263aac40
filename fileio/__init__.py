"""fileio: small file helpers shared by every package (stdlib only, Drake-free).

:mod:`fileio.atomic` - write a file atomically (a temporary file in the same folder, then
``os.replace``), so a reader never sees a half-written file and a failure leaves the old one.

:mod:`fileio.output_set` - write a run's several output files as one set (staged, then committed
with a journal), so a killed or failing run never leaves files of two runs side by side.
"""

from fileio.atomic import atomic_path, open_atomic, write_bytes, write_text
from fileio.output_set import OutputFolderError, output_set, read_manifest, recover

__all__ = ["OutputFolderError", "atomic_path", "open_atomic", "output_set", "read_manifest",
           "recover", "write_bytes", "write_text"]
