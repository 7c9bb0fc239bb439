#!/usr/bin/env python3
"""An independent Foxglove WebSocket client for torso's tests (the `websockets` package, no
Foxglove code). Two modes:

  foxglove_peer.py listen ws://HOST:PORT OUT.json --topics /cmd_vel,/torso/state --count N
      connects with the `foxglove.sdk.v1` subprotocol, records the advertised channels,
      subscribes to TOPICS and stores the first N message payloads of each (with their
      timestamps) in OUT.json.

  foxglove_peer.py compare OUT.json LOG.mcap
      prints JSON: for each recorded topic, how many messages arrived and how many equal a
      message of the MCAP log with the same log time byte for byte; and whether every
      advertised channel has the log's topic, encodings and schema.
"""
import asyncio
import json
import struct
import sys
import time


async def listen(url, out, topics, count, timeout):
    import websockets

    deadline = time.monotonic() + timeout
    got = {t: [] for t in topics}
    channels = {}
    subs = {}
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        while time.monotonic() < deadline and any(len(v) < count for v in got.values()):
            try:
                msg = await asyncio.wait_for(ws.recv(), timeout=max(0.1, deadline - time.monotonic()))
            except (asyncio.TimeoutError, websockets.exceptions.ConnectionClosed):
                break
            if isinstance(msg, str):
                m = json.loads(msg)
                if m.get("op") == "advertise":
                    new = []
                    for c in m["channels"]:
                        channels[c["id"]] = c
                        if c["topic"] in got and c["id"] not in subs.values():
                            sid = len(subs) + 1
                            subs[sid] = c["id"]
                            new.append({"id": sid, "channelId": c["id"]})
                    if new:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                continue
            if msg[0] != 1:
                continue
            sid, ts = struct.unpack_from("<IQ", msg, 1)
            topic = channels[subs[sid]]["topic"]
            if len(got[topic]) < count:
                got[topic].append([ts, msg[13:].hex()])
    with open(out, "w") as f:
        json.dump({"channels": list(channels.values()), "messages": got, "protocol": "foxglove.sdk.v1"}, f)


def compare(recorded, log):
    from mcap.reader import make_reader

    with open(recorded) as f:
        rec = json.load(f)
    by_time = {}
    log_channels = {}
    with open(log, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            log_channels[channel.topic] = {
                "encoding": channel.message_encoding,
                "schemaName": schema.name,
                "schemaEncoding": schema.encoding,
                "schema": schema.data.decode(),
            }
            by_time.setdefault((channel.topic, message.log_time), []).append(message.data.hex())
        f.seek(0)
        summary = make_reader(f).get_summary()
        declared = sorted(c.topic for c in summary.channels.values()) if summary else []
    result = {"topics": {}, "channels_match": True, "advertised": [], "log_channels": declared}
    for topic, msgs in rec["messages"].items():
        matched = sum(1 for ts, data in msgs if data in by_time.get((topic, ts), []))
        result["topics"][topic] = {"received": len(msgs), "matched": matched}
    for c in rec["channels"]:
        result["advertised"].append(c["topic"])
        result["advertised"].sort()
        want = log_channels.get(c["topic"])
        if want is None:
            continue  # a channel the log has no message on (its declaration is not a message)
        same = (
            c["encoding"] == want["encoding"]
            and c["schemaName"] == want["schemaName"]
            and c["schemaEncoding"] == want["schemaEncoding"]
            and c["schema"] == want["schema"]
        )
        if not same:
            result["channels_match"] = False
            result.setdefault("differ", []).append(c["topic"])
    print(json.dumps(result))


def main(argv):
    if len(argv) >= 4 and argv[1] == "listen":
        topics, count, timeout = ["/cmd_vel"], 50, 30.0
        rest = argv[4:]
        while rest:
            k, v = rest[0], rest[1]
            rest = rest[2:]
            if k == "--topics":
                topics = v.split(",")
            elif k == "--count":
                count = int(v)
            elif k == "--timeout":
                timeout = float(v)
        asyncio.run(listen(argv[2], argv[3], topics, count, timeout))
    elif len(argv) == 4 and argv[1] == "compare":
        compare(argv[2], argv[3])
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
