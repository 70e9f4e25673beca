"""sinscal import rosbag on bags written by ROS's own rosbag (python3-rosbag, python3-sensor-msgs):
an uncompressed bag of sensor_msgs/Imu on two topics with jittered stamps is read back exactly
(the rates times each message's own interval, the first one the nominal); a bz2 bag, a wrong
topic and a topic of another type are refused naming the bag. Usage: python3 THIS SINSCAL_EXE"""
import os
import subprocess
import sys
import tempfile

import rosbag
import rospy
from sensor_msgs.msg import Imu
from std_msgs.msg import String

# Shortest round-trip doubles on both sides, rate times interval in one multiplication each.
ROUND_OFF = 1e-12


def imu_message(k, stamp):
    m = Imu()
    m.header.seq = k
    m.header.stamp = stamp
    m.header.frame_id = "imu_link" if k % 2 else "imu"
    m.orientation.w = 1.0
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = 0.1 * k, -0.2, 0.3 + 1e-3 * k
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = 0.01, -0.02 * k, 9.81
    return m


def stamps(n):
    # 100 Hz with a host clock's jitter: every 7th step 0.009 s, every 11th 0.0104 s (integer ns).
    t_ns = 1700000000 * 10**9 + 123456789
    out = []
    for k in range(n):
        if k:
            t_ns += 9000000 if k % 7 == 0 else 10400000 if k % 11 == 0 else 10000000
        out.append(rospy.Time(t_ns // 10**9, t_ns % 10**9))
    return out


def write_bag(path, compression, n=200):
    with rosbag.Bag(path, "w", compression=compression, chunk_threshold=4096) as bag:
        for k, t in enumerate(stamps(n)):
            bag.write("/imu/data", imu_message(k, t), t)
            if k % 10 == 0:
                bag.write("/imu/other", imu_message(k, t), t)
                s = String()
                s.data = "note %d" % k
                bag.write("/notes", s, t)


def run(exe, *args):
    return subprocess.run([exe, "import", *args], capture_output=True, text=True)


def main():
    exe = sys.argv[1]
    failures = []
    with tempfile.TemporaryDirectory() as d:
        bag = os.path.join(d, "imu.bag")
        write_bag(bag, rosbag.Compression.NONE)
        out = os.path.join(d, "imu.csv")
        r = run(exe, "rosbag", bag, "--topic", "/imu/data", "--rate-hz", "100", "--out", out, "--quiet")
        if r.returncode != 0:
            failures.append("import failed: " + r.stderr)
        else:
            rows = [list(map(float, line.split(","))) for line in open(out).read().splitlines()[1:]]
            ts = stamps(200)
            if len(rows) != 200:
                failures.append("expected 200 rows, got %d" % len(rows))
            for k, row in enumerate(rows):
                t = ts[k].secs + 1e-9 * ts[k].nsecs
                dt = 0.01 if k == 0 else t - (ts[k - 1].secs + 1e-9 * ts[k - 1].nsecs)
                m = imu_message(k, ts[k])
                expected = [t, m.angular_velocity.x * dt, m.angular_velocity.y * dt, m.angular_velocity.z * dt,
                            m.linear_acceleration.x * dt, m.linear_acceleration.y * dt, m.linear_acceleration.z * dt]
                for c, (got, want) in enumerate(zip(row, expected)):
                    if abs(got - want) > ROUND_OFF * max(1.0, abs(want)):
                        failures.append("row %d column %d: %r against %r" % (k + 2, c + 1, got, want))
        compressed = os.path.join(d, "bz2.bag")
        write_bag(compressed, rosbag.Compression.BZ2, 50)
        r = run(exe, "rosbag", compressed, "--topic", "/imu/data", "--out", os.path.join(d, "b.csv"))
        if r.returncode != 1 or "compressed with bz2" not in r.stderr or "bz2.bag" not in r.stderr:
            failures.append("bz2 bag: expected exit 1 naming the compression, got %d: %s" % (r.returncode, r.stderr))
        if os.path.exists(os.path.join(d, "b.csv")):
            failures.append("bz2 bag: an output was left behind")
        r = run(exe, "rosbag", bag, "--topic", "/imu/missing", "--out", os.path.join(d, "c.csv"))
        if r.returncode != 1 or "/imu/data" not in r.stderr:
            failures.append("missing topic: expected exit 1 listing the topics, got %d: %s" % (r.returncode, r.stderr))
        r = run(exe, "rosbag", bag, "--topic", "/notes", "--out", os.path.join(d, "c.csv"))
        if r.returncode != 1 or "std_msgs/String" not in r.stderr:
            failures.append("String topic: expected exit 1 naming the type, got %d: %s" % (r.returncode, r.stderr))
    for f in failures[:20]:
        print(f)
    if failures:
        sys.exit(1)
    print("rosbag import: 200 messages read back exactly; bz2, a missing topic and a String topic refused")


if __name__ == "__main__":
    main()
