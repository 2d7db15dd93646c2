"""What the vehicle's MAVLink FTP server serves: its read-only file tree (docs/mavlink.md 3.9).

Role: the one place that names the served paths::

    @PARAM/param.pck        the parameter table, packed (``param_file``; MAVProxy, QGC)
    metadata/general.json   component metadata, general (``metadata``; QGC)
    metadata/parameters.json  component metadata, parameters
    log/NAME.tlog           the recorded logs (``logs.LogStore``)

The parameter file is generated at every open from the values held then; the metadata files once
at start (definitions do not change while running). No docs/model.md equation.
"""

from __future__ import annotations

from hgar_fc.mavlink.ftp import Directory, GeneratedFile, directory
from hgar_fc.mavlink.logs import LogStore
from hgar_fc.mavlink.metadata import GENERAL_FILE, METADATA_DIR, PARAMETER_FILE, ComponentMetadata
from hgar_fc.mavlink.param_file import param_file
from hgar_fc.params import ParamRegistry

PARAM_DIR = "@PARAM"
PARAM_FILE = "param.pck"
LOG_DIR = "log"


def vehicle_tree(registry: ParamRegistry, metadata: ComponentMetadata, logs: LogStore) -> Directory:
    """The root directory of the served tree."""
    return directory(
        [
            (
                PARAM_DIR,
                directory(
                    [(PARAM_FILE, GeneratedFile(lambda q: param_file(list(registry.items()), q)))]
                ),
            ),
            (
                METADATA_DIR,
                directory(
                    [
                        (GENERAL_FILE, GeneratedFile(lambda q: metadata.general)),
                        (PARAMETER_FILE, GeneratedFile(lambda q: metadata.parameters)),
                    ]
                ),
            ),
            (LOG_DIR, logs.ftp_directory()),
        ]
    )
