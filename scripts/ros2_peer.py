#!/usr/bin/env python3
"""An independent ROS 2 peer for the tests of `torso run --ros2` (crates/torso-cli/tests/ros2_cli.rs).

It is Cyclone DDS (the `cyclonedds` wheel, no ROS install) with the ROS 2 types written out as
final IDL structs under their mangled DDS names, so it checks torso's node against a second DDS
implementation rather than against itself. It starts its participant, then runs the torso command
given after `--` as its child (so both live in the same private network namespace the test made),
and, until that child exits:

- collects every `/cmd_vel` sample (the bits of `linear.x` and `angular.z`) and counts
  `/torso/state` (checking its JSON), `/imu/bar`, `/imu/base` and `/torso/fsr`;
- with `--estop-when-moving`: once the device drives (`linear.x` > 0.05) and the e-stop writer has
  matched torso's reader, publishes `true` on `/torso/estop`, once;
- with `--term-when-moving`: sends the child SIGTERM once the device drives;
- with `--heartbeat`: once the e-stop writer has matched, publishes `false` every 0.1 s, and falls
  silent after the device has been driving for `--silent-after` seconds.

It writes what it saw as JSON to `--out`, with the child's exit code and output. The
Cyclone configuration is `cyclone_lo.xml` beside this script unless CYCLONEDDS_URI is set: the
`lo` interface only, multicast off, peer 127.0.0.1.
"""

import argparse
import json
import os
import signal
import struct
import subprocess
import sys
import time
from dataclasses import dataclass

HERE = os.path.dirname(os.path.abspath(__file__))
os.environ.setdefault("CYCLONEDDS_URI", "file://" + os.path.join(HERE, "cyclone_lo.xml"))

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402
import cyclonedds.idl as idl  # noqa: E402
import cyclonedds.idl.annotations as annotate  # noqa: E402
import cyclonedds.idl.types as types  # noqa: E402


@dataclass
@annotate.final
class Vector3_(idl.IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: types.float64
    y: types.float64
    z: types.float64


@dataclass
@annotate.final
class Twist_(idl.IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3_
    angular: Vector3_


@dataclass
@annotate.final
class Quaternion_(idl.IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: types.float64
    y: types.float64
    z: types.float64
    w: types.float64


@dataclass
@annotate.final
class Time_(idl.IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: types.int32
    nanosec: types.uint32


@dataclass
@annotate.final
class Header_(idl.IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_
    frame_id: str


@dataclass
@annotate.final
class Imu_(idl.IdlStruct, typename="sensor_msgs::msg::dds_::Imu_"):
    header: Header_
    orientation: Quaternion_
    orientation_covariance: types.array[types.float64, 9]
    angular_velocity: Vector3_
    angular_velocity_covariance: types.array[types.float64, 9]
    linear_acceleration: Vector3_
    linear_acceleration_covariance: types.array[types.float64, 9]


@dataclass
@annotate.final
class String_(idl.IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str


@dataclass
@annotate.final
class Bool_(idl.IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool


@dataclass
@annotate.final
class MultiArrayDimension_(idl.IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):
    label: str
    size: types.uint32
    stride: types.uint32


@dataclass
@annotate.final
class MultiArrayLayout_(idl.IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):
    dim: types.sequence[MultiArrayDimension_]
    data_offset: types.uint32


@dataclass
@annotate.final
class Float32MultiArray_(idl.IdlStruct, typename="std_msgs::msg::dds_::Float32MultiArray_"):
    layout: MultiArrayLayout_
    data: types.sequence[types.float32]


def graph_types(gid_bytes):
    """The ROS graph message (`ros_discovery_info`) with a Gid of `gid_bytes`: 16 (uint8[16]) in
    Iron and newer (Jazzy, Kilted, Lyrical), 24 (char[24], the GUID then zeros) in Humble."""

    @dataclass
    @annotate.final
    class Gid_(idl.IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
        data: types.array[types.uint8, gid_bytes]

    @dataclass
    @annotate.final
    class NodeEntitiesInfo_(idl.IdlStruct, typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
        node_namespace: str
        node_name: str
        reader_gid_seq: types.sequence[Gid_]
        writer_gid_seq: types.sequence[Gid_]

    @dataclass
    @annotate.final
    class ParticipantEntitiesInfo_(
        idl.IdlStruct, typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"
    ):
        gid: Gid_
        node_entities_info_seq: types.sequence[NodeEntitiesInfo_]

    return ParticipantEntitiesInfo_


def bits(x):
    """The IEEE-754 bits of a double, as an integer (exact, and tells -0.0 from 0.0)."""
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def gid(g):
    """A Gid as the hex of the DDS GUID it holds (Humble's 24 bytes are the GUID then zeros;
    other padding is kept, so that it cannot match a GUID)."""
    b = bytes(g.data)
    return b[:16].hex() if not any(b[16:]) else b.hex()


def valid(samples):
    """Skips the InvalidSample objects take() yields when a writer goes away."""
    return [s for s in samples if not type(s).__name__ == "InvalidSample"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--estop-when-moving", action="store_true")
    ap.add_argument("--heartbeat", action="store_true")
    ap.add_argument("--silent-after", type=float, default=1.0)
    ap.add_argument("--term-when-moving", action="store_true", help="SIGTERM the child once it drives")
    ap.add_argument("--namespace", default="/", help="torso's [ros2] namespace (its topics')")
    ap.add_argument("--gid-bytes", type=int, choices=(16, 24), default=16,
                    help="the Gid size of torso's ROS distribution: 16 (Jazzy), 24 (Humble)")
    ap.add_argument("--timeout", type=float, default=120.0, help="kill the child after this long")
    ap.add_argument("cmd", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    cmd = a.cmd[1:] if a.cmd[:1] == ["--"] else a.cmd
    if not cmd:
        ap.error("give the torso command after --")

    ns = a.namespace.strip("/")
    rt = "rt/" + (ns + "/" if ns else "")

    dp = DomainParticipant(a.domain)
    reliable = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(10000),
    )
    best_effort = Qos(
        Policy.Reliability.BestEffort,
        Policy.Durability.Volatile,
        Policy.History.KeepLast(1000),
    )
    cmd_rd = DataReader(dp, Topic(dp, rt + "cmd_vel", Twist_), qos=reliable)
    state_rd = DataReader(dp, Topic(dp, rt + "torso/state", String_), qos=reliable)
    bar_rd = DataReader(dp, Topic(dp, rt + "imu/bar", Imu_), qos=best_effort)
    base_rd = DataReader(dp, Topic(dp, rt + "imu/base", Imu_), qos=best_effort)
    fsr_rd = DataReader(dp, Topic(dp, rt + "torso/fsr", Float32MultiArray_), qos=best_effort)
    # The ROS graph: what `ros2 node list` and `ros2 node info` read (not an `rt/` topic).
    graph_rd = DataReader(
        dp,
        Topic(dp, "ros_discovery_info", graph_types(a.gid_bytes)),
        qos=Qos(
            Policy.Reliability.Reliable(duration(seconds=1)),
            Policy.Durability.TransientLocal,
            Policy.History.KeepLast(100),
        ),
    )
    estop_wr = None
    if a.estop_when_moving or a.heartbeat:
        estop_wr = DataWriter(
            dp,
            Topic(dp, rt + "torso/estop", Bool_),
            qos=Qos(
                Policy.Reliability.Reliable(duration(seconds=1)),
                Policy.Durability.Volatile,
                Policy.History.KeepLast(10),
            ),
        )

    out = {
        "cmd_vel": [],
        "counts": {"/torso/state": 0, "/imu/bar": 0, "/imu/base": 0, "/torso/fsr": 0},
        "bad_state_json": 0,
        "states": [],
        "imu_frames": [],
        "fsr_channels": None,
        "cmd_vel_matched_s": None,
        "first_cmd_vel_s": None,
        "estop_matched_s": None,
        "estop_sent_s": None,
        "stopped_s": None,
        "heartbeats": 0,
        "silent_s": None,
        "moving_s": None,
        "ros_nodes": {},
        "cmd_vel_writers": [],
    }
    t0 = time.monotonic()
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The child's pipes are read after it exits; torso prints little (a line a second).
    next_beat = 0.0
    silent = False
    killed = False
    while True:
        now = time.monotonic() - t0
        ended = child.poll() is not None
        if out["cmd_vel_matched_s"] is None and cmd_rd.get_subscription_matched_status().current_count > 0:
            out["cmd_vel_matched_s"] = now
        for s in valid(cmd_rd.take(N=1000)):
            if out["first_cmd_vel_s"] is None:
                out["first_cmd_vel_s"] = now
            out["cmd_vel"].append([bits(s.linear.x), bits(s.angular.z)])
            if (
                out["estop_sent_s"] is not None
                and out["stopped_s"] is None
                and s.linear.x == 0.0
                and s.angular.z == 0.0
            ):
                # The first zero command back after the e-stop went out: the round trip.
                out["stopped_s"] = now
            if s.linear.x > 0.05 and out["moving_s"] is None:
                out["moving_s"] = now
        for s in valid(state_rd.take(N=1000)):
            out["counts"]["/torso/state"] += 1
            try:
                st = json.loads(s.data)["state"]
                if not out["states"] or out["states"][-1] != st:
                    out["states"].append(st)
            except (ValueError, KeyError, TypeError):
                out["bad_state_json"] += 1
        for topic, rd in (("/imu/bar", bar_rd), ("/imu/base", base_rd)):
            for s in valid(rd.take(N=1000)):
                out["counts"][topic] += 1
                if s.header.frame_id not in out["imu_frames"]:
                    out["imu_frames"].append(s.header.frame_id)
        for s in valid(graph_rd.take(N=100)):
            for n in s.node_entities_info_seq:
                out["ros_nodes"][n.node_namespace.rstrip("/") + "/" + n.node_name] = {
                    "readers": [gid(g) for g in n.reader_gid_seq],
                    "writers": [gid(g) for g in n.writer_gid_seq],
                }
        for h in cmd_rd.get_matched_publications():
            try:
                key = cmd_rd.get_matched_publication_data(h).key.bytes.hex()
            except Exception:  # the writer went away between the two calls
                continue
            if key not in out["cmd_vel_writers"]:
                out["cmd_vel_writers"].append(key)
        for s in valid(fsr_rd.take(N=1000)):
            out["counts"]["/torso/fsr"] += 1
            out["fsr_channels"] = len(s.data)
        if a.term_when_moving and out["moving_s"] is not None and out.get("term_s") is None and not ended:
            child.send_signal(signal.SIGTERM)
            out["term_s"] = now
        if estop_wr is not None and not ended:
            matched = estop_wr.get_publication_matched_status().current_count > 0
            if matched and out["estop_matched_s"] is None:
                out["estop_matched_s"] = now
            if (
                a.estop_when_moving
                and matched
                and out["moving_s"] is not None
                and out["estop_sent_s"] is None
            ):
                estop_wr.write(Bool_(data=True))
                out["estop_sent_s"] = now
            if a.heartbeat and matched and not silent:
                if out["moving_s"] is not None and now - out["moving_s"] >= a.silent_after:
                    silent = True
                    out["silent_s"] = now
                elif now >= next_beat:
                    estop_wr.write(Bool_(data=False))
                    out["heartbeats"] += 1
                    next_beat = now + 0.1
        if ended:
            break
        if now > a.timeout:
            child.kill()
            killed = True
            child.wait()
            break
        time.sleep(0.01)
    stdout, stderr = child.communicate()
    out["torso_rc"] = child.returncode
    out["torso_killed"] = killed
    out["torso_stdout"] = stdout
    out["torso_stderr"] = stderr
    with open(a.out, "w") as f:
        json.dump(out, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
