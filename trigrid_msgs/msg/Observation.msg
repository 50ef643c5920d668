# The world's per-step message to one robot: the start of step `step` of the discrete clock k.
std_msgs/Header header
uint32 step
uint32 robot_id
geometry_msgs/Point position   # odometry: the robot's position in its own private frame
bool moved                     # result of the previous move command (false: refused or stayed)
Neighbour[] neighbours         # robots within comm range now
SensedVertices sensed          # vertices of the grid the robot reported last, within sensing range
bool finished                  # the run is over: the robot should shut down
geometry_msgs/Point[] targets  # target search: hidden targets within sensing range, own frame
RadioMessage[] radio           # the radio: what robots within rc sent at the last step, as sent
