#!/usr/bin/env python3
"""Converts a CARMEN text log (FLASER / ROBOTLASER1 / ODOM) to a ROS 1 bag.

Usage:
    carmen_to_bag.py IN.log[.gz] OUT.bag [--laser-x X] [--range-max 50.0]
                     [--laser-message auto|FLASER|ROBOTLASER1]

The input may be gzipped or plain (detected by its magic bytes). Lines other than FLASER,
ROBOTLASER1 and ODOM (PARAM, NEFF, SYNC, '#' comments, ...) are ignored, except that
`PARAM robot_frontlaser_offset` gives the FLASER laser mount when --laser-x is not given.

Bag layout (what the replay tool reads):
    /tf_static   tf2_msgs/TFMessage, one static transform base_link -> laser, written first
                 (connection header latching=1).
    /scan        sensor_msgs/LaserScan, frame `laser`. Readings >= range_max are +inf
                 (REP 117). FLASER: angle_min = -pi/2, angle_increment = pi/n (n beams over
                 180 degrees, 1 degree apart for n = 180: the SICK logs keep 180 of the 181
                 beams, so pi/(n-1) would stretch every scan and blur a map drawn from them),
                 range_max from --range-max (CARMEN FLASER lines carry no maximum range; the
                 SICK writes 81.83 m for "no return" and the Intel log's longest real reading
                 is 25.4 m, so 50 m separates the two). ROBOTLASER1: its own start angle,
                 angular resolution and maximum range; remissions become intensities when
                 there is one per beam.
    /odom        nav_msgs/Odometry, odom -> base_link: drifting wheel odometry (see below),
                 twist from the ODOM line's tv and rv.
    /reference   geometry_msgs/PoseStamped, frame `map`: the scan's robot pose (FLASER x y
                 theta, ROBOTLASER1 robot pose), at the scan's stamp.
Message stamps are the log's timestamps (the `timestamp` field, not the logger's). Scans are
written in log order with their stamps as they are, even non-increasing ones; bag record
times are the stamps made non-decreasing (record time = max(previous record time, stamp)).

Odometry. In SLAM-corrected logs (the Radish/Intel log) the ODOM stream is re-anchored to the
corrected pose after every scan: the ODOM line right after a scan repeats the scan's pose
(within 1e-3 in x, y and theta; its timestamp is 0 or junk) and the raw odometry that follows
continues from that pose. Such an "echo" is skipped: the jump to it is not integrated, but it
becomes the base for the next relative motion. Every other ODOM line contributes its motion
relative to the previous line (or echo), expressed in that pose's frame and composed onto the
running integrated pose, which starts at the first ODOM pose. This gives the drifting
odometry the robot really had. ODOM lines whose stamps are duplicate, backward in time or
junk (<= 0 or not finite) still contribute their motion but publish nothing: the motion is
carried into the next message. A message is published for every other ODOM line and one at
each scan's stamp (the integrated pose as of that scan's line), so the replay always finds
odometry at a scan's stamp. If a scan's stamp is not after the last published odometry stamp
(the log stamps a scan with its preceding ODOM's time, which can be older than the ODOM lines
logged before it), the queued ODOM messages since the previous scan with stamps >= the scan's
are dropped in favour of the scan's one; their motion is in it. A scan whose stamp is not
after the previous scan's gets no odometry message (the replay drops such scans).

A summary of the counts is printed to stdout. Exit code 0 on success, 2 on bad input.
"""

import argparse
import gzip
import math
import sys

import genpy
import rosbag
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

ECHO_TOLERANCE = 1e-3  # metres and radians: an ODOM this close to the scan's pose is an echo
DEFAULT_RANGE_MAX = 50.0
LASER_MESSAGES = ("FLASER", "ROBOTLASER1")


class LogError(Exception):
    """A malformed line or an unusable input file."""


def wrap_angle(a):
    """Wraps an angle to [-pi, pi).

    Args:
        a: angle in radians.

    Returns:
        The equivalent angle in [-pi, pi).
    """
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def compose(a, b):
    """Composes two SE(2) poses, a * b.

    Args:
        a: (x, y, theta) of frame b's parent.
        b: (x, y, theta) relative to a.

    Returns:
        The (x, y, theta) of b in a's parent frame.
    """
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap_angle(a[2] + b[2]))


def relative(a, b):
    """The SE(2) pose of b in a's frame, inverse(a) * b.

    Args:
        a: (x, y, theta).
        b: (x, y, theta) in the same frame as a.

    Returns:
        (x, y, theta) of b relative to a.
    """
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    return (c * dx + s * dy, -s * dx + c * dy, wrap_angle(b[2] - a[2]))


def same_pose(a, b, tol=ECHO_TOLERANCE):
    """Tells whether two poses agree within tol in x, y and (wrapped) theta.

    Args:
        a: (x, y, theta).
        b: (x, y, theta).
        tol: tolerance in metres and radians.

    Returns:
        True if they agree.
    """
    return (abs(a[0] - b[0]) <= tol and abs(a[1] - b[1]) <= tol
            and abs(wrap_angle(a[2] - b[2])) <= tol)


def valid_stamp(t):
    """Tells whether a log timestamp can be published (finite and positive).

    Args:
        t: seconds.

    Returns:
        True if usable.
    """
    return math.isfinite(t) and t > 0.0


def to_time(t):
    """Converts seconds to a genpy.Time, rounded to the nanosecond (negatives become 0).

    Args:
        t: seconds (float).

    Returns:
        genpy.Time.
    """
    if not math.isfinite(t) or t <= 0.0:
        return genpy.Time(0, 0)
    ns = int(round(t * 1e9))
    return genpy.Time(ns // 1000000000, ns % 1000000000)


def yaw_quaternion(q, yaw):
    """Fills a geometry_msgs Quaternion with a rotation about z.

    Args:
        q: the Quaternion message to fill.
        yaw: the angle in radians.
    """
    q.x = 0.0
    q.y = 0.0
    q.z = math.sin(0.5 * yaw)
    q.w = math.cos(0.5 * yaw)


def open_log(path):
    """Opens a log as text, gunzipping it if it starts with the gzip magic bytes.

    Args:
        path: the file path.

    Returns:
        A text file object.
    """
    with open(path, "rb") as f:
        magic = f.read(2)
    if magic == b"\x1f\x8b":
        return gzip.open(path, "rt", encoding="ascii", errors="replace")
    return open(path, "rt", encoding="ascii", errors="replace")


def floats(tokens, lineno):
    """Parses tokens as floats.

    Args:
        tokens: strings.
        lineno: line number for error messages.

    Returns:
        A list of floats.

    Raises:
        LogError: a token is not a number.
    """
    try:
        return [float(t) for t in tokens]
    except ValueError as e:
        raise LogError(f"line {lineno}: {e}") from None


def parse_flaser(tokens, lineno, range_max):
    """Parses `FLASER n r1..rn x y theta odom_x odom_y odom_theta timestamp host logger_ts`.

    Args:
        tokens: the whitespace-split line.
        lineno: line number for error messages.
        range_max: the maximum range to give the scan [m].

    Returns:
        A scan dict: stamp, angle_min, angle_increment, range_max, ranges, intensities,
        pose (the reference x, y, theta), mount (None: given by --laser-x or PARAM).

    Raises:
        LogError: the line is malformed.
    """
    try:
        n = int(tokens[1])
    except (IndexError, ValueError):
        raise LogError(f"line {lineno}: FLASER without a beam count") from None
    if n <= 0 or len(tokens) < 2 + n + 7:
        raise LogError(f"line {lineno}: FLASER with {n} beams has {len(tokens)} fields")
    ranges = floats(tokens[2:2 + n], lineno)
    rest = floats(tokens[2 + n:2 + n + 7], lineno)
    return {
        "type": "FLASER",
        "stamp": rest[6],
        "angle_min": -0.5 * math.pi,
        "angle_increment": math.pi / n,
        "range_max": range_max,
        "ranges": ranges,
        "intensities": [],
        "pose": (rest[0], rest[1], rest[2]),
        "mount": None,
    }


def parse_robotlaser1(tokens, lineno):
    """Parses a ROBOTLASER1 line.

    Layout: ROBOTLASER1 laser_type start_angle field_of_view angular_resolution maximum_range
    accuracy remission_mode num_readings [range_readings] num_remissions [remissions]
    laser_pose_x laser_pose_y laser_pose_theta robot_pose_x robot_pose_y robot_pose_theta
    laser_tv laser_rv forward_safety_dist side_safety_dist turn_axis timestamp hostname
    logger_timestamp.

    Args:
        tokens: the whitespace-split line.
        lineno: line number for error messages.

    Returns:
        A scan dict (see parse_flaser) with the robot pose as reference and the laser pose
        relative to the robot pose as mount.

    Raises:
        LogError: the line is malformed.
    """
    try:
        head = floats(tokens[1:8], lineno)
        n = int(tokens[8])
        ranges = floats(tokens[9:9 + n], lineno)
        m = int(tokens[9 + n])
        remissions = floats(tokens[10 + n:10 + n + m], lineno)
        tail = floats(tokens[10 + n + m:10 + n + m + 12], lineno)
    except (IndexError, ValueError):
        raise LogError(f"line {lineno}: malformed ROBOTLASER1") from None
    if n <= 0 or len(ranges) != n or len(remissions) != m or len(tail) != 12:
        raise LogError(f"line {lineno}: ROBOTLASER1 with {len(tokens)} fields is too short")
    _, start_angle, _, resolution, max_range = head[:5]
    laser_pose = tuple(tail[0:3])
    robot_pose = tuple(tail[3:6])
    return {
        "type": "ROBOTLASER1",
        "stamp": tail[11],
        "angle_min": start_angle,
        "angle_increment": resolution,
        "range_max": max_range,
        "ranges": ranges,
        "intensities": remissions if m == n else [],
        "pose": robot_pose,
        "mount": relative(robot_pose, laser_pose),
    }


def parse_odom(tokens, lineno):
    """Parses `ODOM x y theta tv rv accel timestamp host logger_timestamp`.

    Args:
        tokens: the whitespace-split line.
        lineno: line number for error messages.

    Returns:
        An odometry dict: pose (x, y, theta), tv, rv, stamp.

    Raises:
        LogError: the line is malformed.
    """
    if len(tokens) < 8:
        raise LogError(f"line {lineno}: ODOM with {len(tokens)} fields")
    v = floats(tokens[1:8], lineno)
    return {"pose": (v[0], v[1], v[2]), "tv": v[3], "rv": v[4], "stamp": v[6]}


def parse_log(lines, range_max):
    """Parses the lines of a CARMEN log into events in log order.

    Args:
        lines: an iterable of text lines.
        range_max: the FLASER maximum range [m].

    Returns:
        (events, params, other): events is a list of ("scan", dict) and ("odom", dict)
        tuples, params a dict of PARAM name -> value string, other the number of ignored
        lines.

    Raises:
        LogError: a FLASER, ROBOTLASER1 or ODOM line is malformed.
    """
    events, params, other = [], {}, 0
    for lineno, line in enumerate(lines, 1):
        tokens = line.split()
        if not tokens:
            continue
        kind = tokens[0]
        if kind == "FLASER":
            events.append(("scan", parse_flaser(tokens, lineno, range_max)))
        elif kind == "ROBOTLASER1":
            events.append(("scan", parse_robotlaser1(tokens, lineno)))
        elif kind == "ODOM":
            events.append(("odom", parse_odom(tokens, lineno)))
        else:
            if kind == "PARAM" and len(tokens) >= 3:
                params[tokens[1]] = tokens[2]
            other += 1
    return events, params, other


class Converter:
    """Turns parsed events into output records, integrating the odometry.

    Attributes:
        out: output records in log order, dicts with key "topic" (/scan, /odom or
            /reference), "stamp" and the topic's payload.
        stats: counters for the summary.
    """

    def __init__(self, laser_message="auto"):
        """Initialises an empty conversion.

        Args:
            laser_message: "FLASER", "ROBOTLASER1" or "auto"; scans of the other type are
                skipped (they still define echoes).
        """
        self.laser_message = laser_message
        self.out = []
        self.stats = {
            "scans": 0, "skipped_scans": 0, "odom_lines": 0, "echoes": 0, "junk_stamps": 0,
            "nonincreasing_scan_stamps": 0, "odom_not_published": 0, "odom_dropped_for_scan": 0,
            "scans_without_odom": 0, "odom_messages": 0, "mount_changes": 0,
        }
        self.mount = None
        self._pose = None  # integrated odometry pose
        self._base = None  # raw pose the next relative motion is measured from
        self._twist = (0.0, 0.0)
        self._last_odom_stamp = -math.inf
        self._last_scan_stamp = None
        self._pending_echo = None  # pose of the last scan, until the next ODOM line

    def run(self, events):
        """Processes all events.

        Args:
            events: the output of parse_log.

        Returns:
            self.
        """
        kind = self.laser_message
        if kind == "auto":
            types = {e["type"] for k, e in events if k == "scan"}
            kind = "ROBOTLASER1" if "ROBOTLASER1" in types else "FLASER"
        for k, e in events:
            if k == "odom":
                self._odom(e)
            elif e["type"] == kind:
                self._scan(e)
            else:
                self._pending_echo = e["pose"]
                self.stats["skipped_scans"] += 1
        return self

    def _publish_odom(self, stamp):
        """Queues an odometry record with the current integrated pose.

        Args:
            stamp: its stamp.
        """
        self.out.append({"topic": "/odom", "stamp": stamp, "pose": self._pose,
                         "twist": self._twist})
        self._last_odom_stamp = stamp

    def _odom(self, e):
        """Handles one ODOM line.

        Args:
            e: the parsed ODOM dict.
        """
        self.stats["odom_lines"] += 1
        raw = e["pose"]
        echo_of, self._pending_echo = self._pending_echo, None
        if echo_of is not None and same_pose(raw, echo_of):
            self.stats["echoes"] += 1
            if e["stamp"] != 0.0:
                self.stats["junk_stamps"] += 1
            if self._pose is None:
                self._pose = raw
            self._base = raw  # re-anchored: the raw motion after it starts here
            return
        if self._pose is None:
            self._pose = raw
        else:
            self._pose = compose(self._pose, relative(self._base, raw))
        self._base = raw
        self._twist = (e["tv"], e["rv"])
        stamp = e["stamp"]
        if not valid_stamp(stamp):
            self.stats["junk_stamps"] += 1
        if valid_stamp(stamp) and stamp > self._last_odom_stamp:
            self._publish_odom(stamp)
        else:
            self.stats["odom_not_published"] += 1

    def _scan(self, e):
        """Handles one scan line.

        Args:
            e: the parsed scan dict.
        """
        self.stats["scans"] += 1
        stamp = e["stamp"]
        self._pending_echo = e["pose"]
        if e["mount"] is not None:
            if self.mount is None:
                self.mount = e["mount"]
            elif not same_pose(self.mount, e["mount"]):
                self.stats["mount_changes"] += 1
        increasing = self._last_scan_stamp is None or stamp > self._last_scan_stamp
        if not increasing:
            self.stats["nonincreasing_scan_stamps"] += 1
        self._last_scan_stamp = stamp if increasing else self._last_scan_stamp
        if self._pose is not None and increasing and valid_stamp(stamp):
            if stamp <= self._last_odom_stamp:
                # Only the ODOM records queued since the previous scan can go: a scan's own
                # records end with its /reference, which stops the loop.
                while (self.out and self.out[-1]["topic"] == "/odom"
                       and self.out[-1]["stamp"] >= stamp):
                    self.out.pop()
                    self.stats["odom_dropped_for_scan"] += 1
                self._last_odom_stamp = next(
                    (r["stamp"] for r in reversed(self.out) if r["topic"] == "/odom"), -math.inf)
            if stamp > self._last_odom_stamp:
                self._publish_odom(stamp)
            else:
                self.stats["scans_without_odom"] += 1
        else:
            self.stats["scans_without_odom"] += 1
        self.out.append({"topic": "/scan", "stamp": stamp, "scan": e})
        self.out.append({"topic": "/reference", "stamp": stamp, "pose": e["pose"]})


def scan_message(scan):
    """Builds a LaserScan from a scan dict.

    Args:
        scan: see parse_flaser.

    Returns:
        sensor_msgs/LaserScan.
    """
    msg = LaserScan()
    msg.header.stamp = to_time(scan["stamp"])
    msg.header.frame_id = "laser"
    n = len(scan["ranges"])
    msg.angle_min = scan["angle_min"]
    msg.angle_increment = scan["angle_increment"]
    msg.angle_max = scan["angle_min"] + (n - 1) * scan["angle_increment"]
    msg.time_increment = 0.0
    msg.scan_time = 0.0
    msg.range_min = 0.0
    msg.range_max = scan["range_max"]
    rmax = scan["range_max"]
    msg.ranges = [r if r < rmax else math.inf for r in scan["ranges"]]
    msg.intensities = list(scan["intensities"])
    return msg


def odom_message(stamp, pose, twist=(0.0, 0.0)):
    """Builds an Odometry message odom -> base_link.

    Args:
        stamp: seconds.
        pose: (x, y, theta).
        twist: (forward velocity, yaw rate).

    Returns:
        nav_msgs/Odometry.
    """
    msg = Odometry()
    msg.header.stamp = to_time(stamp)
    msg.header.frame_id = "odom"
    msg.child_frame_id = "base_link"
    msg.pose.pose.position.x = pose[0]
    msg.pose.pose.position.y = pose[1]
    yaw_quaternion(msg.pose.pose.orientation, pose[2])
    msg.twist.twist.linear.x = twist[0]
    msg.twist.twist.angular.z = twist[1]
    return msg


def reference_message(stamp, pose):
    """Builds a PoseStamped in the map frame.

    Args:
        stamp: seconds.
        pose: (x, y, theta).

    Returns:
        geometry_msgs/PoseStamped.
    """
    msg = PoseStamped()
    msg.header.stamp = to_time(stamp)
    msg.header.frame_id = "map"
    msg.pose.position.x = pose[0]
    msg.pose.position.y = pose[1]
    yaw_quaternion(msg.pose.orientation, pose[2])
    return msg


def tf_static_message(stamp, mount):
    """Builds the static transform base_link -> laser.

    Args:
        stamp: seconds.
        mount: (x, y, theta) of the laser in base_link.

    Returns:
        tf2_msgs/TFMessage with one transform.
    """
    t = TransformStamped()
    t.header.stamp = to_time(stamp)
    t.header.frame_id = "base_link"
    t.child_frame_id = "laser"
    t.transform.translation.x = mount[0]
    t.transform.translation.y = mount[1]
    yaw_quaternion(t.transform.rotation, mount[2])
    return TFMessage(transforms=[t])


def write_bag(path, records, mount, callerid):
    """Writes output records to a bag, /tf_static first, record times non-decreasing.

    Args:
        path: output bag path.
        records: dicts with "topic" and "stamp" and the topic's payload: "scan" (a scan
            dict) for /scan, "pose" and optional "twist" for /odom, "pose" for /reference.
        mount: (x, y, theta) of the laser in base_link.
        callerid: the node name to put in the /tf_static connection header.
    """
    first = next((r["stamp"] for r in records if valid_stamp(r["stamp"])), 0.0)
    t_prev = to_time(first)
    with rosbag.Bag(path, "w") as bag:
        tf_msg = tf_static_message(first, mount)
        header = {
            "topic": "/tf_static",
            "type": tf_msg._type,
            "md5sum": tf_msg._md5sum,
            "message_definition": tf_msg._full_text,
            "callerid": callerid,
            "latching": "1",
        }
        bag.write("/tf_static", tf_msg, t_prev, connection_header=header)
        for r in records:
            topic = r["topic"]
            if topic == "/scan":
                msg = scan_message(r["scan"])
            elif topic == "/odom":
                msg = odom_message(r["stamp"], r["pose"], r.get("twist", (0.0, 0.0)))
            else:
                msg = reference_message(r["stamp"], r["pose"])
            t = to_time(r["stamp"])
            if t < t_prev:
                t = t_prev
            bag.write(topic, msg, t)
            t_prev = t


def main(argv=None):
    """Command-line entry point.

    Args:
        argv: the arguments (sys.argv[1:] when None).

    Returns:
        The exit code.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("log", help="CARMEN log, plain or gzipped")
    parser.add_argument("bag", help="output bag")
    parser.add_argument("--laser-x", type=float, default=None,
                        help="FLASER laser mount ahead of base_link [m] (default: the log's "
                             "PARAM robot_frontlaser_offset, else 0)")
    parser.add_argument("--range-max", type=float, default=DEFAULT_RANGE_MAX,
                        help="FLASER maximum range [m]; readings at or beyond it become +inf")
    parser.add_argument("--laser-message", choices=("auto",) + LASER_MESSAGES, default="auto",
                        help="which scan lines to use (auto: ROBOTLASER1 if present)")
    args = parser.parse_args(argv)
    try:
        with open_log(args.log) as f:
            events, params, other = parse_log(f, args.range_max)
    except (OSError, LogError) as e:
        print(f"carmen_to_bag: {e}", file=sys.stderr)
        return 2
    conv = Converter(args.laser_message).run(events)
    if conv.stats["scans"] == 0:
        print("carmen_to_bag: no scans in the log", file=sys.stderr)
        return 2
    mount = conv.mount
    if mount is None or args.laser_x is not None:
        laser_x = args.laser_x
        if laser_x is None:
            try:
                laser_x = float(params.get("robot_frontlaser_offset", 0.0))
            except ValueError:
                laser_x = 0.0
        mount = (laser_x, 0.0, 0.0)
    conv.stats["odom_messages"] = sum(1 for r in conv.out if r["topic"] == "/odom")
    try:
        write_bag(args.bag, conv.out, mount, "/carmen_to_bag")
    except (OSError, rosbag.ROSBagException) as e:
        print(f"carmen_to_bag: {e}", file=sys.stderr)
        return 2
    s = conv.stats
    print(f"{args.log} -> {args.bag}")
    print(f"  scans: {s['scans']} ({s['nonincreasing_scan_stamps']} with non-increasing stamps, "
          f"{s['skipped_scans']} of the other laser message type skipped)")
    print(f"  odom lines: {s['odom_lines']} (echoes skipped: {s['echoes']}, junk stamps: "
          f"{s['junk_stamps']}, not published for their stamp: {s['odom_not_published']}, "
          f"dropped for a scan's stamp: {s['odom_dropped_for_scan']})")
    print(f"  odom messages: {s['odom_messages']} (scans without one: "
          f"{s['scans_without_odom']})")
    print(f"  other lines ignored: {other}; laser mount: x {mount[0]:.3f} y {mount[1]:.3f} "
          f"yaw {mount[2]:.4f}" + (f" (changes {s['mount_changes']} times; first kept)"
                                   if s["mount_changes"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
