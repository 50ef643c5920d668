# A vertex of the robot's current grid within sensing range, in the robot's own frame.
geometry_msgs/Point position
bool free        # the vertex lies in W (inside the region, outside every obstacle)
bool reachable   # the straight segment from the robot to the vertex lies in W
