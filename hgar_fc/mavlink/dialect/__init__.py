"""The HGAR MAVLink dialect: ``hgar.xml`` (source) and ``hgar.py`` (generated, committed).

Role: docs/mavlink.md 5 and 8. ``hgar.py`` is pymavlink mavgen output (Python, MAVLink 2.0) and is
regenerated only by ``tools/gen_dialect.py``; a drift test fails if it differs from the XML. Import
it as ``from hgar_fc.mavlink.dialect import hgar``; it is not imported here because it is large.
No units or equations live here.
"""

from pathlib import Path

XML_PATH = Path(__file__).with_name("hgar.xml")
"""The dialect source, shipped as package data."""
