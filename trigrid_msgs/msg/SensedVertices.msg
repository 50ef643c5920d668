# The vertices of the robot's current grid within sensing range, as parallel arrays (entry i
# of each is vertex i): vertex i is the label (a[i], b[i]) of the grid the robot's last state
# reported (its `grid`: q + a r n1 + b r n2 in the robot's own frame, like MapFragment's). A
# label names a vertex in any frame and costs no message object per vertex each way.
int32[] a
int32[] b
bool[] free        # the vertex lies in W (inside the region, outside every obstacle)
bool[] reachable   # the straight segment from the robot to the vertex lies in W
