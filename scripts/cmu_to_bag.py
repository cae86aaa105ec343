#!/usr/bin/env python3
"""Converts a CMU 16-831 robot log (Wean Hall, `robotdata*.log`) to a ROS 1 bag.

Usage:
    cmu_to_bag.py IN.log OUT.bag [--laser-x 0.25] [--range-max 50.0] [--range-bias 0.0]

Input records (instruct.txt), centimetres and radians, `ts` in seconds from the start of
the run:
    O x y theta ts                           odometry pose of the robot
    L x y theta xl yl thetal r1 ... r180 ts  robot pose (interpolated odometry), laser pose
                                             and 180 ranges, counterclockwise from the right

Bag layout (the same as carmen_to_bag.py's, without /reference: the log has no reference
poses and its odometry frame is unrelated to the map):
    /tf_static   base_link -> laser, x = --laser-x (the laser is 25 cm ahead of the robot
                 centre; the L records' laser poses say the same, and a difference of more
                 than 1 cm is reported).
    /scan        sensor_msgs/LaserScan, frame `laser`, metres; angle_min = -pi/2,
                 angle_increment = pi/180 (see BEAM_INCREMENT); readings >= range_max (the
                 SICK's 81.83 m "no return") are +inf. --range-bias B subtracts B from
                 every other reading: robotdata1.log's ranges are about 0.17 m longer than
                 wean.dat's walls predict from the correctly tracked poses, at every
                 distance from 0 to 8 m (an offset, not a scale; docs/benchmarks.md, Wean).
    /odom        nav_msgs/Odometry odom -> base_link, metres, twist zero: one per O record
                 and one per L record (its interpolated robot pose) at the scan's stamp, so
                 that the replay finds odometry at every scan. Records whose stamps are not
                 after the last odometry stamp publish nothing.
Bag record times are the stamps made non-decreasing. A summary is printed to stdout. Exit
code 0 on success, 2 on bad input.
"""

import argparse
import importlib.util
import math
import os
import sys

NUM_BEAMS = 180
# The readings are a SICK LMS sweep at 1 degree resolution: 180 of them "span 180 degrees"
# starting from the right, i.e. beam i looks at -90 + i degrees (the last one at +89
# degrees; the sensor's 181st beam at +90 is not in the log). pi/(n-1) would spread them over
# 180 degrees exactly and stretch every scan by 1/179 (the same trap as the CARMEN FLASER logs
# of that sensor, whose maps are sharp with pi/n and blurred with pi/(n-1)).
BEAM_INCREMENT = math.pi / NUM_BEAMS
ANGLE_MIN = -0.5 * math.pi
DEFAULT_LASER_X = 0.25
DEFAULT_RANGE_MAX = 50.0
CM = 0.01


def load_carmen_to_bag():
    """Imports carmen_to_bag.py from this script's directory (its bag-writing helpers).

    Returns:
        The module.
    """
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "carmen_to_bag.py")
    spec = importlib.util.spec_from_file_location("carmen_to_bag", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


carmen = load_carmen_to_bag()


class LogError(Exception):
    """A malformed line."""


def parse_log(lines):
    """Parses the O and L records of a CMU log.

    Args:
        lines: an iterable of text lines.

    Returns:
        A list of ("odom", (x, y, theta, ts)) and ("scan", (robot_pose, laser_pose, ranges,
        ts)) tuples in log order, metres and radians; ranges is a list of NUM_BEAMS floats.

    Raises:
        LogError: a record is malformed or of an unknown type.
    """
    events = []
    for lineno, line in enumerate(lines, 1):
        tokens = line.split()
        if not tokens:
            continue
        try:
            values = [float(t) for t in tokens[1:]]
        except ValueError as e:
            raise LogError(f"line {lineno}: {e}") from None
        if tokens[0] == "O":
            if len(values) != 4:
                raise LogError(f"line {lineno}: O record with {len(values)} values, not 4")
            events.append(("odom", (values[0] * CM, values[1] * CM, values[2], values[3])))
        elif tokens[0] == "L":
            if len(values) != 7 + NUM_BEAMS:
                raise LogError(f"line {lineno}: L record with {len(values)} values, not "
                               f"{7 + NUM_BEAMS}")
            robot = (values[0] * CM, values[1] * CM, values[2])
            laser = (values[3] * CM, values[4] * CM, values[5])
            ranges = [r * CM for r in values[6:6 + NUM_BEAMS]]
            events.append(("scan", (robot, laser, ranges, values[-1])))
        else:
            raise LogError(f"line {lineno}: unknown record type '{tokens[0]}'")
    return events


def convert(events, range_max, range_bias=0.0):
    """Turns parsed events into output records (see carmen_to_bag.write_bag).

    Args:
        events: the output of parse_log.
        range_max: the scans' maximum range [m].
        range_bias: subtracted from every reading below range_max [m].

    Returns:
        (records, stats): records in log order, stats a dict of counters, among them
        "mount_offsets": the laser poses of the L records relative to their robot poses.
    """
    records = []
    stats = {"scans": 0, "odom_records": 0, "odom_messages": 0, "odom_not_published": 0,
             "nonincreasing_scan_stamps": 0, "mount_offsets": []}
    last_odom = -math.inf
    last_scan = -math.inf
    for kind, e in events:
        if kind == "odom":
            stats["odom_records"] += 1
            pose, stamp = e[:3], e[3]
        else:
            robot, laser, ranges, stamp = e
            stats["scans"] += 1
            if stamp <= last_scan:
                stats["nonincreasing_scan_stamps"] += 1
            last_scan = max(last_scan, stamp)
            stats["mount_offsets"].append(carmen.relative(robot, laser))
            pose = robot
        if stamp > last_odom:
            records.append({"topic": "/odom", "stamp": stamp, "pose": pose})
            stats["odom_messages"] += 1
            last_odom = stamp
        elif kind == "odom":
            stats["odom_not_published"] += 1
        if kind == "scan":
            if range_bias:
                ranges = [r - range_bias if r < range_max else r for r in ranges]
            scan = {"stamp": stamp, "angle_min": ANGLE_MIN, "angle_increment": BEAM_INCREMENT,
                    "range_max": range_max, "ranges": ranges, "intensities": []}
            records.append({"topic": "/scan", "stamp": stamp, "scan": scan})
    return records, stats


def main(argv=None):
    """Command-line entry point.

    Args:
        argv: the arguments (sys.argv[1:] when None).

    Returns:
        The exit code.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("log", help="CMU robotdata log")
    parser.add_argument("bag", help="output bag")
    parser.add_argument("--laser-x", type=float, default=DEFAULT_LASER_X,
                        help="laser mount ahead of the robot centre [m]")
    parser.add_argument("--range-max", type=float, default=DEFAULT_RANGE_MAX,
                        help="maximum range [m]; readings at or beyond it become +inf")
    parser.add_argument("--range-bias", type=float, default=0.0,
                        help="subtracted from every reading below --range-max [m]")
    args = parser.parse_args(argv)
    try:
        with carmen.open_log(args.log) as f:
            events = parse_log(f)
    except (OSError, LogError) as e:
        print(f"cmu_to_bag: {e}", file=sys.stderr)
        return 2
    records, stats = convert(events, args.range_max, args.range_bias)
    if stats["scans"] == 0:
        print("cmu_to_bag: no laser records in the log", file=sys.stderr)
        return 2
    mount = (args.laser_x, 0.0, 0.0)
    worst = max(math.hypot(m[0] - mount[0], m[1] - mount[1]) for m in stats["mount_offsets"])
    try:
        carmen.write_bag(args.bag, records, mount, "/cmu_to_bag")
    except (OSError, carmen.rosbag.ROSBagException) as e:
        print(f"cmu_to_bag: {e}", file=sys.stderr)
        return 2
    print(f"{args.log} -> {args.bag}")
    print(f"  scans: {stats['scans']} ({stats['nonincreasing_scan_stamps']} with non-increasing "
          f"stamps); odom records: {stats['odom_records']} ({stats['odom_not_published']} not "
          f"published for their stamp); odom messages: {stats['odom_messages']}")
    print(f"  laser mount x {args.laser_x:.3f} m; the L records' laser poses differ from it by "
          f"up to {worst * 100:.2f} cm" + (" (more than 1 cm: check --laser-x)"
                                           if worst > 0.01 else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
