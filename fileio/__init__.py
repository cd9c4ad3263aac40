"""fileio: small file helpers shared by every package (stdlib only, Drake-free).

:mod:`fileio.atomic` - write a file atomically (a temporary file in the same folder, then
``os.replace``), so a reader never sees a half-written file and a failure leaves the old one.
:mod:`fileio.csv_out` - CSV tables written atomically;
:mod:`fileio.errors` - :class:`UserError`, the one type of a user's mistake (a bad file or flag);
:mod:`fileio.json_out` - JSON that is always valid (non-finite numbers written as null);
:mod:`fileio.output_set` - write a run's several output files as one set (staged, then committed
with a journal), so a killed or failing run never leaves files of two runs side by side.
"""

from fileio.atomic import atomic_path, open_atomic, write_bytes, write_text
from fileio.csv_out import write_csv
from fileio.errors import UserError, where
from fileio.json_out import finite_json, write_json
from fileio.output_set import OutputFolderError, output_set, read_manifest, recover

__all__ = ["OutputFolderError", "UserError", "atomic_path", "finite_json", "open_atomic",
           "output_set", "read_manifest", "recover", "where", "write_bytes", "write_csv",
           "write_json", "write_text"]
