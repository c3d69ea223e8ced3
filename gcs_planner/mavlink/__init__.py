"""MAVLink: the ground side only: the link (`link`), flight commands and following (`flight`), connection strings, signing, the wire."""
