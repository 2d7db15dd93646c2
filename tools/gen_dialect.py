"""Regenerate hgar_fc/mavlink/dialect/hgar.py from hgar.xml with pymavlink's mavgen.

Role: the one way the generated dialect module is made (docs/mavlink.md 5 and 8). Python output,
MAVLink
wire protocol 2.0, XML validated against mavgen's schema when lxml is installed.

Includes: hgar.xml includes development.xml, which pulls in common.xml, standard.xml and
minimal.xml. mavgen resolves includes relative to the including file, so this tool copies hgar.xml
into a temporary directory next to copies of the XML files that pymavlink itself ships in
``pymavlink/dialects/v20`` (pymavlink is pinned to 2.4.50 in pyproject.toml, so the base definitions
are fixed by the pin rather than duplicated in this repository). The generated module embeds only
file basenames, so the output does not depend on where the files lived.

Usage:
    python tools/gen_dialect.py            # rewrite hgar.py
    python tools/gen_dialect.py --check    # exit 1 if the committed hgar.py differs from the XML
"""

from __future__ import annotations

import argparse
import contextlib
import io
import shutil
import sys
import tempfile
from pathlib import Path

import pymavlink
from pymavlink.generator import mavgen, mavparse

ROOT = Path(__file__).resolve().parents[1]
DIALECT_DIR = ROOT / "hgar_fc" / "mavlink" / "dialect"
XML_PATH = DIALECT_DIR / "hgar.xml"
MODULE_PATH = DIALECT_DIR / "hgar.py"
PYMAVLINK_XML_DIR = Path(pymavlink.__file__).resolve().parent / "dialects" / "v20"


def generate(xml_path: Path = XML_PATH) -> str:
    """Return the text of the Python module mavgen generates from ``xml_path``."""
    with tempfile.TemporaryDirectory(prefix="hgar_dialect_") as tmp:
        work = Path(tmp)
        for base in PYMAVLINK_XML_DIR.glob("*.xml"):
            shutil.copyfile(base, work / base.name)
        shutil.copyfile(xml_path, work / xml_path.name)
        out = work / (xml_path.stem + ".py")
        opts = mavgen.Opts(
            str(out), wire_protocol=mavparse.PROTOCOL_2_0, language="Python3", validate=True
        )
        log = io.StringIO()
        # mavgen reports progress and errors on stdout; keep it for the error message only.
        with contextlib.redirect_stdout(log):
            ok = mavgen.mavgen(opts, [str(work / xml_path.name)])
        if not ok or not out.exists():
            raise RuntimeError(f"mavgen failed on {xml_path}:\n{log.getvalue()}")
        return out.read_text(encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--check",
        action="store_true",
        help="do not write; exit 1 if the committed module differs from what the XML generates",
    )
    args = parser.parse_args(argv)
    text = generate()
    if args.check:
        current = MODULE_PATH.read_text(encoding="utf-8") if MODULE_PATH.exists() else ""
        if current != text:
            print(
                f"{MODULE_PATH.relative_to(ROOT)} is out of date with {XML_PATH.name}; "
                "run: python tools/gen_dialect.py",
                file=sys.stderr,
            )
            return 1
        print(f"{MODULE_PATH.relative_to(ROOT)} is up to date")
        return 0
    MODULE_PATH.write_text(text, encoding="utf-8")
    print(f"wrote {MODULE_PATH.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
