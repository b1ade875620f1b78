"""Safe XML parsing of robot files (URDF, MJCF) written by someone else: no DTDs, no entities.

An XML entity can expand a few hundred bytes into gigabytes (a "billion laughs") or pull in another file
(an external entity). Robot descriptions never need either, so every robot file is parsed with defusedxml,
which refuses both, before yourdfpy or MuJoCo see it.
"""

from __future__ import annotations

from pathlib import Path
from xml.etree.ElementTree import Element, ParseError

import defusedxml
import defusedxml.ElementTree as SafeET

from bfc.errors import BfcError

__all__ = ["ParseError", "UnsafeXmlError", "iter_start_tags", "parse_root"]

UnsafeXmlError = defusedxml.DefusedXmlException
"""Raised for a DTD, an entity declaration or an external reference."""


def parse_root(path: str | Path) -> Element:
    """The root element of an XML file, parsed without DTDs or entities.

    Raises:
        ParseError: Not well-formed XML.
        BfcError: The file declares a DTD or entities (refused: robot files need neither).
        OSError: The file cannot be read.
    """
    try:
        return SafeET.parse(path, forbid_dtd=True).getroot()
    except UnsafeXmlError as exc:
        raise refused(path, exc) from None


def iter_start_tags(path: str | Path) -> str | None:
    """The root element's tag, read lazily with the same protections (None if not well-formed)."""
    try:
        for _event, elem in SafeET.iterparse(path, events=("start",), forbid_dtd=True):
            return elem.tag
    except (ParseError, OSError):
        return None
    except UnsafeXmlError as exc:
        raise refused(path, exc) from None
    return None


def refused(path: str | Path, exc: Exception) -> BfcError:
    """The error for an XML file with a DTD or entities."""
    return BfcError(
        f"the XML declares a DTD or entities ({type(exc).__name__}), which bfc refuses in robot files: they can "
        "expand to gigabytes or read other files",
        file=path,
        fix="remove the <!DOCTYPE ...> / <!ENTITY ...> declarations (URDF and MJCF need none)",
    )
