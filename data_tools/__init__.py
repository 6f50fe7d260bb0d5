"""Data tools: the lidar simulator, readers for CARMEN logs and ROS bags, inspection."""
