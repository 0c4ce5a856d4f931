#!/usr/bin/env python3
"""Writes the first N stereo frames of an EuRoC/ASL folder into a ROS 1 bag with Debian's rosbag:
/cam0/image_raw and /cam1/image_raw as sensor_msgs/CompressedImage (the PNG files as they are),
and every ground-truth row as geometry_msgs/TransformStamped world -> body on /vicon/body.

usage: euroc_to_bag.py EUROC_DIR OUT.bag N
"""
import csv
import os
import sys

import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import CompressedImage


def stamp(ns):
    return rospy.Time(secs=ns // 1000000000, nsecs=ns % 1000000000)


def rows(path):
    with open(path) as f:
        return [r for r in csv.reader(f) if r and not r[0].startswith("#")]


def main():
    root, out, count = sys.argv[1], sys.argv[2], int(sys.argv[3])
    mav = os.path.join(root, "mav0")
    with rosbag.Bag(out, "w") as bag:
        for cam in ("cam0", "cam1"):
            for ns, name in [(int(r[0]), r[1].strip()) for r in rows(os.path.join(mav, cam, "data.csv"))][:count]:
                msg = CompressedImage()
                msg.header.stamp = stamp(ns)
                msg.header.frame_id = cam
                msg.format = "png"
                with open(os.path.join(mav, cam, "data", name), "rb") as f:
                    msg.data = f.read()
                bag.write("/%s/image_raw" % cam, msg, msg.header.stamp)
        for r in rows(os.path.join(mav, "state_groundtruth_estimate0", "data.csv")):
            msg = TransformStamped()
            msg.header.stamp = stamp(int(r[0]))
            msg.header.frame_id = "world"
            msg.child_frame_id = "body"
            msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = map(float, r[1:4])
            w, x, y, z = map(float, r[4:8])
            msg.transform.rotation.w, msg.transform.rotation.x = w, x
            msg.transform.rotation.y, msg.transform.rotation.z = y, z
            bag.write("/vicon/body", msg, msg.header.stamp)


if __name__ == "__main__":
    main()
