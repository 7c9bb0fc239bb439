#!/usr/bin/env python3
"""Reads a `torso run` MCAP log with the standard Python readers (mcap, mcap-ros2-support),
independently of torso's own reader, and prints what it found as JSON: profile, channels with
their schemas and encodings, message counts, and the /cmd_vel commands decoded from CDR.

With a replay CSV (`torso replay --output`) as second argument it also compares the logged
/cmd_vel commands with the replayed v, w row for row and reports the first difference.
"""
import csv
import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def main() -> int:
    path = sys.argv[1]
    out = {"channels": {}, "counts": {}}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        header = reader.get_header()
        out["profile"] = header.profile
        for ch in summary.channels.values():
            schema = summary.schemas.get(ch.schema_id)
            out["channels"][ch.topic] = {
                "message_encoding": ch.message_encoding,
                "schema": schema.name if schema else None,
                "schema_encoding": schema.encoding if schema else None,
            }
        out["counts"] = {
            summary.channels[cid].topic: n
            for cid, n in summary.statistics.channel_message_counts.items()
        }
        cmds = []
        states = []
        imu_frames = set()
        for schema, channel, message in reader.iter_messages(topics=["/torso/state"]):
            states.append(json.loads(message.data))
        for schema, channel, message, decoded in reader.iter_decoded_messages(
            topics=["/cmd_vel", "/imu/bar", "/imu/base"]
        ):
            if channel.topic == "/cmd_vel":
                cmds.append((decoded.linear.x, decoded.angular.z))
            else:
                imu_frames.add(decoded.header.frame_id)
                q = decoded.orientation
                norm = (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z) ** 0.5
                if abs(norm - 1.0) > 0.1:
                    out.setdefault("bad_quaternions", 0)
                    out["bad_quaternions"] += 1
        out["imu_frames"] = sorted(imu_frames)
        out["commands"] = len(cmds)
        out["moving_commands"] = sum(1 for v, w in cmds if v != 0.0 or w != 0.0)
        out["last_command"] = cmds[-1] if cmds else None
        out["states"] = sorted({s["state"] for s in states})
        out["cmd_matches_state"] = all(
            c == (s["v"], s["w"]) for c, s in zip(cmds, states)
        ) and len(cmds) == len(states)
    if len(sys.argv) > 2:
        with open(sys.argv[2], newline="") as f:
            rows = list(csv.DictReader(f))
        replayed = [(float(r["v"]), float(r["w"])) for r in rows]
        out["replay_rows"] = len(replayed)
        diff = [i for i, (a, b) in enumerate(zip(cmds, replayed)) if a != b]
        out["replay_first_difference"] = diff[0] if diff else None
        out["replay_identical"] = not diff and len(cmds) == len(replayed)
    json.dump(out, sys.stdout, indent=1, sort_keys=True)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
