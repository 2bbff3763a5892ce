"""A client of the Foxglove WebSocket protocol (subprotocol ``foxglove.sdk.v1``), as Foxglove's
app speaks it, for the live view's tests: the server's info and channels, subscriptions and
the messages they bring, client channels and messages published on them. Messages of a
``cdr`` channel with a ``ros2msg`` schema are decoded with rosbags from the schema text the
server advertised alone (what Foxglove has to go by), not with the ROS packages.

Frames (binary, little-endian): server to client ``0x01`` | u32 subscription id | u64 log time
(ns) | payload; client to server ``0x01`` | u32 client channel id | payload.
"""

from __future__ import annotations

import json
import struct
import time
from typing import Any

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from websockets.sync.client import ClientConnection, connect

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01
SEPARATOR = "=" * 80


def typestore_for(schema_name: str, schema_text: str) -> Any:
    """A rosbags type store holding ``schema_name`` and its dependencies, from a ``ros2msg``
    schema (the root's definition, then ``=====`` / ``MSG: pkg/Type`` sections)."""
    store = get_typestore(Stores.EMPTY)
    sections = schema_text.split(SEPARATOR + "\n")
    types: dict[str, Any] = {}
    types.update(get_types_from_msg(sections[0], schema_name))
    for section in sections[1:]:
        header, _, body = section.partition("\n")
        assert header.startswith("MSG: "), header
        name = header[len("MSG: "):].strip()
        if "/msg/" not in name:
            pkg, _, kind = name.partition("/")
            name = f"{pkg}/msg/{kind}"
        types.update(get_types_from_msg(body, name))
    store.register(types)
    return store


class FoxgloveClient:
    """One connection; use as a context manager."""

    def __init__(self, url: str, timeout: float = 10.0) -> None:
        self.url = url
        self.timeout = timeout
        self.ws: ClientConnection | None = None
        self._connection: Any = None
        self.info: dict[str, Any] = {}
        self.channels: dict[int, dict[str, Any]] = {}  # the server's, by id
        self.subscriptions: dict[int, dict[str, Any]] = {}  # subscription id -> channel
        self.messages: list[tuple[str, int, bytes]] = []  # (topic, log time, payload)
        self.texts: list[dict[str, Any]] = []  # every other JSON message
        self._stores: dict[int, Any] = {}
        self._next_id = 1

    def __enter__(self) -> FoxgloveClient:
        deadline = time.monotonic() + self.timeout
        while True:  # the server may not listen yet
            try:
                self._connection = connect(self.url, subprotocols=[SUBPROTOCOL],
                                           open_timeout=2.0)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        self.ws = self._connection.__enter__()  # connect() is a context manager
        assert self.ws.subprotocol == SUBPROTOCOL
        self.info = self._next_text()
        assert self.info["op"] == "serverInfo", self.info
        return self

    def __exit__(self, *exc: object) -> None:
        if self.ws is not None:
            self._connection.__exit__(None, None, None)

    def _next_text(self) -> dict[str, Any]:
        assert self.ws is not None
        while True:
            frame = self.ws.recv(timeout=self.timeout)
            if isinstance(frame, str):
                return json.loads(frame)
            self._binary(frame)

    def _binary(self, frame: bytes) -> None:
        if frame[0] != MESSAGE_DATA:
            return
        sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
        channel = self.subscriptions.get(sub_id)
        if channel is not None:
            self.messages.append((channel["topic"], log_time, frame[13:]))

    def _text(self, msg: dict[str, Any]) -> None:
        if msg.get("op") == "advertise":
            for channel in msg["channels"]:
                self.channels[channel["id"]] = channel
        elif msg.get("op") == "unadvertise":
            for cid in msg["channelIds"]:
                self.channels.pop(cid, None)
        else:
            self.texts.append(msg)

    def pump(self, seconds: float) -> None:
        """Read what the server sends for ``seconds``."""
        assert self.ws is not None
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            try:
                frame = self.ws.recv(timeout=left)
            except TimeoutError:
                return
            if isinstance(frame, str):
                self._text(json.loads(frame))
            else:
                self._binary(frame)

    def wait_for_channels(self, topics: set[str], timeout: float = 30.0) -> dict[str, int]:
        """The server's channel ids of ``topics``, once it advertises them all."""
        end = time.monotonic() + timeout
        while True:
            have = {c["topic"]: cid for cid, c in self.channels.items()}
            if topics <= set(have):
                return {t: have[t] for t in topics}
            if time.monotonic() > end:
                raise AssertionError(f"never advertised: {sorted(topics - set(have))}; "
                                     f"advertised: {sorted(have)}")  # fmt: skip
            self.pump(0.2)

    def subscribe(self, channel_ids: list[int]) -> None:
        assert self.ws is not None
        subs = []
        for cid in channel_ids:
            sub_id = self._next_id
            self._next_id += 1
            self.subscriptions[sub_id] = self.channels[cid]
            subs.append({"id": sub_id, "channelId": cid})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def advertise(self, topic: str, encoding: str, schema_name: str) -> int:
        """A client channel; its id."""
        assert self.ws is not None
        cid = self._next_id
        self._next_id += 1
        self.ws.send(json.dumps({"op": "advertise", "channels": [
            {"id": cid, "topic": topic, "encoding": encoding, "schemaName": schema_name}]}))
        return cid

    def publish(self, channel_id: int, payload: bytes) -> None:
        assert self.ws is not None
        self.ws.send(bytes([MESSAGE_DATA]) + struct.pack("<I", channel_id) + payload)

    def decode(self, topic: str, payload: bytes) -> Any:
        """A message of ``topic`` decoded from its channel's advertised ros2msg schema."""
        cid, channel = next((i, c) for i, c in self.channels.items() if c["topic"] == topic)
        assert (channel["encoding"], channel["schemaEncoding"]) == ("cdr", "ros2msg"), channel
        store = self._stores.get(cid)
        if store is None:
            store = self._stores[cid] = typestore_for(channel["schemaName"], channel["schema"])
        return store.deserialize_cdr(payload, channel["schemaName"])
