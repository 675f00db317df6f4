"""rosbag2 MCAP bags without ROS: writing, reading, completeness; the stack's topic names
and message layouts.
"""
