"""gridodom: learned 2D lidar odometry on local occupancy grids."""

__version__ = "0.1.0"
