"""A client speaking protocol version 9 over a raw socket: the robot's refusal, byte for byte."""

from __future__ import annotations

import socket
import struct
import sys

from common import emit

with socket.create_connection((sys.argv[1], 1337), timeout=5) as s:
    s.sendall(struct.pack("<IIIHH", 0, 0, 16, 9, 50000))
    reply = b""
    while len(reply) < 15:
        chunk = s.recv(64)
        if not chunk:
            break
        reply += chunk
command, command_id, size, status, version = struct.unpack("<IIIBH", reply[:15])
emit({"command": command, "size": size, "status": status, "version": version})
