# The vertices of the robot's current grid within sensing range, in the robot's own frame, as
# parallel arrays (entry i of each is vertex i): the world sends a robot a few dozen a step,
# and a message object per vertex cost the world and the robot a Python object each way.
geometry_msgs/Point[] position
bool[] free        # the vertex lies in W (inside the region, outside every obstacle)
bool[] reachable   # the straight segment from the robot to the vertex lies in W
