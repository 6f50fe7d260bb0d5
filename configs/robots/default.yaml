# A small differential-drive indoor robot. Its radius is the clearance the
# simulator keeps from every obstacle and the inflation radius of the grid.
name: default
description: "small differential-drive indoor robot, 0.2 m radius"
radius_m: 0.2
