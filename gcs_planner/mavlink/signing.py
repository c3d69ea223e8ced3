"""MAVLink 2 message signing: one key file format and one way to switch it on, for both sides.

A key file holds the 32-byte secret either raw (exactly 32 bytes) or as 64 hexadecimal
characters (whitespace ignored), which is what `openssl rand -hex 32 > key` produces. With a key
set, outgoing packets are signed and incoming unsigned or wrongly signed packets are rejected
by pymavlink's parser (they surface as BAD_DATA "Invalid signature").
"""

from __future__ import annotations

import os
import string
import time
from typing import Any

from ..errors import InputError

KEY_BYTES = 32
_EPOCH_2015 = 1420070400  # MAVLink signing timestamps count 10 us units since 2015-01-01


def load_signing_key(path: str | os.PathLike) -> bytes:
    """The 32-byte secret from a raw or hex key file; InputError says what is wrong."""
    try:
        data = open(path, "rb").read()
    except OSError as exc:
        raise InputError(path, None, f"cannot read signing key ({exc.strerror})") from None
    if len(data) == KEY_BYTES:
        return data
    text = b"".join(data.split()).decode("ascii", errors="replace")
    if len(text) == 2 * KEY_BYTES and all(c in string.hexdigits for c in text):
        return bytes.fromhex(text)
    # a hex file one digit short is 63 hex characters (and a newline), not "64 bytes"
    got = f"{len(text)} hex characters" if text and all(c in string.hexdigits for c in text) else f"{len(data)} bytes"
    raise InputError(path, None, f"signing key must be {KEY_BYTES} raw bytes or {2 * KEY_BYTES} hex characters, got {got}")


def enable_signing(mav: Any, key: bytes, link_id: int = 0) -> None:
    """Sign everything `mav` (a pymavlink MAVLink object) sends; reject unsigned input."""
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.allow_unsigned_callback = None
    mav.signing.link_id = link_id
    mav.signing.timestamp = int((max(time.time(), _EPOCH_2015) - _EPOCH_2015) * 100_000)
